#include "core/audio/audio_level.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace startle::audio {

double to_dbfs(double amplitude) {
  if (!(amplitude > 0)) return AudioLevelMeter::kFloorDbfs;
  return std::max(AudioLevelMeter::kFloorDbfs, 20.0 * std::log10(amplitude));
}

AudioLevelMeter::AudioLevelMeter(int sample_rate, double rate_hz) : sample_rate_(sample_rate) {
  if (sample_rate <= 0) throw std::invalid_argument("level meter: sample rate must be positive");
  if (!(rate_hz > 0 && rate_hz <= sample_rate)) throw std::invalid_argument("level meter: rate must be in (0, sample rate]");
  window_ = static_cast<std::size_t>(std::max(1L, std::lround(sample_rate / rate_hz)));
}

std::vector<AudioLevel> AudioLevelMeter::push(double t_s, const AudioClip& block) {
  check_clip(block, "level meter block");
  if (block.sample_rate != sample_rate_)
    throw AudioError("level meter: block at " + std::to_string(block.sample_rate) + " Hz, meter at " +
                     std::to_string(sample_rate_) + " Hz");
  const std::size_t channels = block.channel_count();
  if (sum_sq_.size() != channels) {  // first block, or the source changed: start a new window
    sum_sq_.assign(channels, 0.0);
    peak_.assign(channels, 0.0);
    filled_ = 0;
  }
  std::vector<AudioLevel> out;
  const std::size_t frames = block.frames();
  for (std::size_t i = 0; i < frames; ++i) {
    if (filled_ == 0) window_t0_ = t_s + static_cast<double>(i) / sample_rate_;
    for (std::size_t c = 0; c < channels; ++c) {
      const double v = block.channels[c][i];
      sum_sq_[c] += v * v;
      peak_[c] = std::max(peak_[c], std::fabs(v));
    }
    if (++filled_ == window_) {
      AudioLevel l;
      l.t_s = window_t0_;
      l.duration_s = static_cast<double>(window_) / sample_rate_;
      for (std::size_t c = 0; c < channels; ++c) {
        l.rms_dbfs.push_back(to_dbfs(std::sqrt(sum_sq_[c] / static_cast<double>(window_))));
        l.peak_dbfs.push_back(to_dbfs(peak_[c]));
      }
      out.push_back(std::move(l));
      std::fill(sum_sq_.begin(), sum_sq_.end(), 0.0);
      std::fill(peak_.begin(), peak_.end(), 0.0);
      filled_ = 0;
    }
  }
  return out;
}

}  // namespace startle::audio
