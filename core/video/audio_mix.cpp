#include "core/video/audio_mix.hpp"

#include <algorithm>
#include <cmath>

#include "core/audio/audio_io.hpp"
#include "core/video/video_error.hpp"

namespace startle::video {

std::vector<float> mix_track(int rate, double duration_s, const std::vector<AudioCue>& cues) {
  if (rate < 8000 || rate > 192000) throw VideoError("audio rate " + std::to_string(rate) + " out of range");
  if (!(duration_s > 0) || duration_s > 3600) throw VideoError("audio track duration out of range");
  const auto n = static_cast<std::size_t>(std::llround(duration_s * rate));
  std::vector<float> track(n, 0.0f);
  for (const auto& cue : cues) {
    if (cue.clip.channels.empty() || cue.clip.frames() == 0) continue;
    if (!std::isfinite(cue.start_s) || std::fabs(cue.start_s) > 1e5 || !std::isfinite(cue.gain)) continue;
    audio::AudioClip mono;
    mono.sample_rate = cue.clip.sample_rate;
    mono.channels = {cue.clip.mono()};
    const auto clip = mono.sample_rate == rate ? mono : audio::resample(mono, rate);
    const auto& x = clip.channels.front();
    const auto offset = static_cast<long long>(std::llround(cue.start_s * rate));
    for (std::size_t i = 0; i < x.size(); ++i) {
      const long long k = offset + static_cast<long long>(i);
      if (k < 0) continue;
      if (k >= static_cast<long long>(n)) break;
      track[static_cast<std::size_t>(k)] += cue.gain * x[i];
    }
  }
  float peak = 0;
  for (float v : track) peak = std::max(peak, std::fabs(v));
  if (peak > 0.99f)
    for (auto& v : track) v *= 0.99f / peak;
  return track;
}

}  // namespace startle::video
