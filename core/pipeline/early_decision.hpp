// When an early clip may name the sound. The hearing delivers early clips (audio.early_clips_s
// after the onset) before the full one; deciding on one saves the wait for the rest. One rule,
// used by the trial's hear stage and by `eval sound --early-policy`, so the eval measures the
// product's decisions.
#pragma once
#include <vector>

namespace startle::pipeline {

struct EarlyDecisionRule {
  // One early clip decides when its most likely class has at least this probability (> 1: never).
  double min_probability = 0.8;
  // Two early clips in a row decide when they name the same most likely class, each with at least
  // this probability (> 1: never). A classifier that is only moderately sure, but is so on 1 s and
  // again on 1.4 s of the sound, rarely changes its mind on the rest (measured in
  // models/sound/default/MODEL.md, "Early decisions").
  double agree_min_probability = 2.0;
};

// Whether the early clip with probabilities `now` decides the sound; `previous` is the early clip
// classified before it in this trial (empty when `now` is the first). Throws std::invalid_argument
// when the two have different lengths.
bool early_clip_decides(const EarlyDecisionRule& rule, const std::vector<float>& now, const std::vector<float>& previous);

// Throws std::invalid_argument naming the setting when a probability is negative or not finite.
void check_early_decision_rule(const EarlyDecisionRule& rule);

}  // namespace startle::pipeline
