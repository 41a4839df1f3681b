// Hear: waits for the trial's captured clips and classifies them. The hearing first delivers
// early clips (audio.early_clips_s after the onset, e.g. 1, 1.5 and 2 s): the first the classifier
// is sure of decides at once; when none is, the full clip (watcher.post_onset_s) decides.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_context.hpp"

namespace startle::pipeline {

struct HearParams {
  double clip_timeout_s = 8;  // from the trial's start: no clip by then fails the trial
  // An early clip decides when its most likely class has at least this probability (> 1: never).
  double early_min_probability = 0.8;
};

struct Heard {
  std::vector<std::string> class_names;
  std::vector<float> probabilities;  // over class_names
  HearingEvent clip;                 // the clip the decision rests on
  bool early = false;                // decided on the early clip
  int clips_classified = 0;
  double clip_wait_ms = -1;          // onset -> that clip available (robot clock)
  double classification_ms = -1;     // classifier compute, summed over the clips classified

  std::string top_class() const;     // "" when there are no classes
  float top_probability() const;
};

// nullopt when the trial was aborted; throws when no clip arrives in time or the classifier
// answers with the wrong number of probabilities.
std::optional<Heard> hear(const SoundClassifierPort& classifier, const TrialGuard& guard, const HearParams& params);

}  // namespace startle::pipeline
