// Microphone levels for a live meter: RMS and peak (dBFS) of each channel over consecutive
// windows of 1/rate_hz seconds of audio, counted in samples so the rate follows the audio clock.
#pragma once
#include <cstddef>
#include <vector>

#include "core/audio/audio_clip.hpp"

namespace startle::audio {

struct AudioLevel {
  double t_s = 0;                  // clock time of the window's first sample
  double duration_s = 0;
  std::vector<double> rms_dbfs;    // per channel; silence is kFloorDbfs
  std::vector<double> peak_dbfs;   // per channel
};

class AudioLevelMeter {
 public:
  static constexpr double kFloorDbfs = -120.0;

  // Throws std::invalid_argument unless sample_rate > 0 and 0 < rate_hz <= sample_rate.
  AudioLevelMeter(int sample_rate, double rate_hz);

  // Adds a block whose first frame is at clock time `t_s` (all blocks at the meter's rate and
  // with the same channel count); returns every window the block completed, in order.
  std::vector<AudioLevel> push(double t_s, const AudioClip& block);

  std::size_t window_frames() const { return window_; }

 private:
  int sample_rate_;
  std::size_t window_;
  std::size_t filled_ = 0;
  double window_t0_ = 0;
  std::vector<double> sum_sq_, peak_;
};

double to_dbfs(double amplitude);  // 20 log10(amplitude), at least AudioLevelMeter::kFloorDbfs

}  // namespace startle::audio
