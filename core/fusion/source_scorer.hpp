// Eq. 2 of the paper: score = p(sound) x detector confidence x (1 - normalised distance) for
// every (sound class, detected object) pair that Table 1 allows, and the verdict: the best
// pair whose sound the classifier is sure of (p >= the "unsure" threshold, or the most likely class
// when that is clearly above chance), or "not in view" when
// no such pair scores at least `min_score`.
#pragma once
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/fusion/relation_table.hpp"

namespace startle::fusion {

inline constexpr const char* kNotInView = "not in view";

struct SoundHypothesis {
  std::string sound;   // a sound class name
  double probability;  // classifier output, [0, 1]
};

// One detected object instance (after cross-view de-duplication).
struct ObjectObservation {
  std::string object;        // mapped scene object (dog|window|human|door|television); others are ignored
  double confidence = 0;     // detector confidence, [0, 1]
  double distance = 1;       // normalised angular distance from the sound direction, [0, 1]
  double bearing_deg = std::numeric_limits<double>::quiet_NaN();  // for the record only
  int view = -1;             // which capture view it came from, -1 if unknown
  int detection = -1;        // index of the detection in that view
};

struct PairScore {
  std::string sound;
  std::string object;     // object class
  std::string instance;   // "dog" or, when a class appears more than once, "human_1", "human_2", ...
  double sound_probability = 0, confidence = 0, distance = 1;
  double score = 0;
  double share = 0;       // score / sum of all pair scores (0 when the sum is 0)
  int observation = -1;   // index into the observations passed to score()
  bool sound_sure = true; // p(sound) >= min_sound_probability, or the top class with p >= top_sound_min_probability:
                          // only such pairs can be the verdict
};

struct Verdict {
  bool in_view = false;
  std::string object;     // the winning object class; empty when not in view
  std::string instance;
  std::string sound;      // the winning pair's sound class; empty when not in view
  double score = 0;
  // Why "not in view": "nothing valid in view" (no pair, or no sure pair while the most likely
  // sound is sure: its source is not in view), "sound unsure" (no pair is sure and neither is the
  // most likely sound) or "best score below threshold".
  std::string reason;
  // The string reported as the trial's verdict: the object name or "not in view".
  std::string label() const { return in_view ? object : std::string(kNotInView); }
};

struct ScoreResult {
  std::vector<PairScore> pairs;  // every valid pair, best first (ties: table order of input)
  Verdict verdict;
};

struct ScorerParams {
  double min_score = 0.05;       // best score below this -> "not in view"
  double min_confidence = 0.0;   // observations below this confidence are not candidates
  // The sound classifier's "unsure" threshold (config sound.unsure_threshold, from the shipped
  // model's MODEL.md): a pair whose p(sound) is below it is scored and shown but never the verdict,
  // so a low-probability class cannot name an object that happens to be in view.
  double min_sound_probability = 0.0;
  // The classifier's most likely class is its answer, so it may name the source from this lower
  // probability (config sound.top_class_min_probability): the gate above exists to stop a *side*
  // class blaming a visible object, and applied to the top class it would discard correct answers
  // (7 % of them at 0.5 in the shipped model's cross-validation, models/sound/default/MODEL.md).
  // 1 disables the exception.
  double top_sound_min_probability = 1.0;
};

class SourceScorer {
 public:
  SourceScorer(RelationTable table, ScorerParams params);

  ScoreResult score(const std::vector<SoundHypothesis>& sounds,
                    const std::vector<ObjectObservation>& observations) const;

  const RelationTable& table() const { return table_; }
  const ScorerParams& params() const { return params_; }

 private:
  RelationTable table_;
  ScorerParams params_;
};

// Pie-chart slices: pairs whose share is below `others_share` are summed into one "others"
// slice (label "others", listing what it holds), as in the paper's Fig. 10.
nlohmann::json pie_slices(const std::vector<PairScore>& pairs, double others_share);

nlohmann::json to_json(const PairScore& p);
nlohmann::json to_json(const Verdict& v);

}  // namespace startle::fusion
