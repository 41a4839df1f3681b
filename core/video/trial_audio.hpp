// Where a trial video's sound comes from: the triggering sound (the stored captured clip, else
// the scenario's sound file aligned on its onset) and the spoken sentence (the stored speech
// WAV, else re-rendered with espeak-ng from the sentence, e.g. for trials on NAO).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/video/audio_mix.hpp"
#include "core/video/trial_timeline.hpp"

namespace startle::video {

struct TrialAudio {
  std::vector<AudioCue> cues;
  std::string sound_origin;   // "captured clip", "scenario <file>", or "" (no triggering sound)
  std::string speech_origin;  // "stored speech", "espeak", or ""
};

// First sample of `mono` whose 5 ms window reaches -20 dB of the loudest window: where an onset
// detector fires on the clean source.
std::size_t onset_sample(const std::vector<float>& mono, int sample_rate);

// `scenario_dirs`: where a scenario trial's file is looked up (built-in and uploaded); `tmp_dir`
// receives a re-rendered speech WAV when needed.
TrialAudio trial_audio(const TrialTimeline& tl, const std::vector<std::filesystem::path>& scenario_dirs,
                       const std::filesystem::path& tmp_dir);

}  // namespace startle::video
