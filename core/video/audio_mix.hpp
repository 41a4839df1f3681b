// The video's sound track: mono cues (the triggering sound, the spoken sentence) resampled to
// one rate and added at their trial times into a track of a fixed length, peak-limited.
#pragma once
#include <vector>

#include "core/audio/audio_clip.hpp"

namespace startle::video {

struct AudioCue {
  audio::AudioClip clip;  // any rate and channel count (mixed to mono)
  double start_s = 0;     // track time of the clip's first sample (negative: its head is cut)
  float gain = 1.0f;
};

// A mono track of round(duration_s * rate) samples. When the sum exceeds full scale the whole
// track is scaled down (no clipping distortion).
std::vector<float> mix_track(int rate, double duration_s, const std::vector<AudioCue>& cues);

}  // namespace startle::video
