// Feeds a recorded 4-channel stream through a SoundWatcher block by block, as the robot would
// deliver it, noting when (in stream samples and in CPU time) each event came out. Used by the
// onset evaluation and the latency benchmark.
#pragma once
#include <cstddef>
#include <vector>

#include "core/audio/sound_watcher.hpp"

namespace startle::audio {

struct ReplayedEvent {
  WatcherEvent event;
  std::size_t emitted_at_sample = 0;  // end of the block whose push() returned it
  double push_cpu_s = 0;              // CPU time of that push() call
  double push_wall_s = 0;             // wall-clock time of that push() call
};

struct ReplayResult {
  std::vector<ReplayedEvent> events;
  double cpu_s = 0;  // total CPU time spent in push()
  std::size_t frames = 0;
};

// `block_frames` ≥ 1; the stream clock starts at `start_time_s`. Keeps CapturedClip audio only
// if `keep_clips` (they are large).
ReplayResult replay_through_watcher(SoundWatcher& watcher, const AudioClip& stream, std::size_t block_frames,
                                    double start_time_s = 0.0, bool keep_clips = false);

// Process CPU time in seconds (for benchmarks).
double process_cpu_seconds();

}  // namespace startle::audio
