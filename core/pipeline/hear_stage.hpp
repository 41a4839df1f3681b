// Hear: waits for the trial's captured clips and classifies them. The hearing first delivers
// early clips (audio.early_clips_s after the onset, e.g. 1, 1.4 and 2 s): the first that the early
// decision rule accepts (core/pipeline/early_decision) decides at once; when none does, the full
// clip (watcher.post_onset_s) decides.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/early_decision.hpp"
#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_context.hpp"

namespace startle::pipeline {

struct HearParams {
  double clip_timeout_s = 8;  // from the trial's start: no clip by then fails the trial
  EarlyDecisionRule early;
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
