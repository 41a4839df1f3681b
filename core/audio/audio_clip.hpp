// A clip of audio as the pipeline passes it around: planar float channels in [-1, 1] plus the
// sample rate. Small value type; validation lives in check_clip().
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "core/audio/audio_error.hpp"

namespace startle::audio {

struct AudioClip {
  int sample_rate = 16000;
  std::vector<std::vector<float>> channels;  // planar, [-1, 1]

  std::size_t frames() const { return channels.empty() ? 0 : channels.front().size(); }
  std::size_t channel_count() const { return channels.size(); }
  double duration_s() const {
    return sample_rate > 0 ? static_cast<double>(frames()) / sample_rate : 0.0;
  }
  // Average of all channels (the classifier and the onset detector work on one channel).
  std::vector<float> mono() const {
    std::vector<float> out(frames(), 0.0f);
    if (channels.empty()) return out;
    for (const auto& ch : channels)
      for (std::size_t i = 0; i < out.size() && i < ch.size(); ++i) out[i] += ch[i];
    const float scale = 1.0f / static_cast<float>(channels.size());
    for (auto& v : out) v *= scale;
    return out;
  }
};

// Throws AudioError (naming `what`) unless the clip has a positive rate, ≥ 1 channel and
// channels of equal length.
inline void check_clip(const AudioClip& clip, const std::string& what) {
  if (clip.sample_rate <= 0) throw AudioError(what + ": sample rate must be positive, got " + std::to_string(clip.sample_rate));
  if (clip.channels.empty()) throw AudioError(what + ": clip has no channels");
  for (const auto& ch : clip.channels)
    if (ch.size() != clip.channels.front().size()) throw AudioError(what + ": channels have different lengths");
}

}  // namespace startle::audio
