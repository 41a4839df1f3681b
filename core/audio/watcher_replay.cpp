#include "core/audio/watcher_replay.hpp"

#include <chrono>
#include <ctime>

namespace startle::audio {

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ReplayResult replay_through_watcher(SoundWatcher& watcher, const AudioClip& stream, std::size_t block_frames, double start_time_s,
                                    bool keep_clips) {
  if (block_frames == 0) throw AudioError("replay: block size must be ≥ 1 frame");
  check_clip(stream, "replay");
  ReplayResult r;
  r.frames = stream.frames();
  AudioClip block;
  block.sample_rate = stream.sample_rate;
  block.channels.resize(stream.channel_count());
  for (std::size_t s = 0; s < stream.frames(); s += block_frames) {
    const std::size_t e = std::min(stream.frames(), s + block_frames);
    for (std::size_t c = 0; c < stream.channel_count(); ++c)
      block.channels[c].assign(stream.channels[c].begin() + static_cast<long>(s), stream.channels[c].begin() + static_cast<long>(e));
    const double t0 = process_cpu_seconds();
    const auto w0 = std::chrono::steady_clock::now();
    auto events = watcher.push(start_time_s + static_cast<double>(s) / stream.sample_rate, block);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double dt = process_cpu_seconds() - t0;
    r.cpu_s += dt;
    for (auto& ev : events) {
      if (auto* c = std::get_if<CapturedClip>(&ev); c && !keep_clips) c->clip = AudioClip{};
      r.events.push_back({std::move(ev), e, dt, wall});
    }
  }
  return r;
}

}  // namespace startle::audio
