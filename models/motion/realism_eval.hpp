// Realism against people: generated fear motions (and, as a baseline, the synthetic
// demonstrations the networks learned from) compared with real motion capture by a classifier
// two-sample test on kinematic features (motion_features.hpp, c2st.hpp).
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "models/motion/c2st.hpp"
#include "models/motion/motion_clip.hpp"
#include "models/motion/motion_features.hpp"
#include "models/motion/motion_generator.hpp"

namespace startle::motion {

struct RealismOptions {
  int samples_per_class = 20;
  std::uint64_t seed = 1000;  // generated motion i of a class uses seed + i; the C2ST uses seed
  SampleOptions sample;       // the product's sampling (temperature, max_seconds, output_fps)
  KinematicFeatureOptions features;
  C2stOptions c2st;           // its seed is replaced by `seed`
};

struct LabelRealism {
  std::string compared_with;  // a generator class of the same name, or "all" generated motions
  std::size_t n_real = 0;
  bool scored = false;        // false: fewer real clips than folds
  bool grouped_by_subject = false;
  double c2st_accuracy = 0, c2st_accuracy_synthetic_baseline = 0;
};

struct RealismReport {
  double c2st_accuracy = 0;                     // generated vs real
  double c2st_accuracy_synthetic_baseline = 0;  // synthetic demonstrations vs real
  std::size_t n_real = 0, n_generated = 0, n_synthetic = 0;
  bool grouped_by_subject = false;  // false when the real clips name fewer than 2 subjects
  std::size_t n_real_skipped = 0, n_generated_skipped = 0, n_synthetic_skipped = 0;  // shorter than the window
  std::map<std::string, LabelRealism> per_class;  // by the real clips' fear_class
  // Mean of each feature (kinematic_feature_names order) per set, to see what tells them apart.
  std::vector<double> mean_real, mean_generated, mean_synthetic;
};

// Generates samples_per_class motions of each of `classes` with `generator` and `options.sample`,
// extracts features from them, from `real` and from `synthetic`, and runs the C2ST overall and
// per real label. Real clips are grouped by subject (actor) so folds hold actors out; generated
// and synthetic rows are their own groups (generated motions have no performer, and the
// synthesiser's two "subjects" are body sizes that the arm-length scaling removes); when the real
// clips (or one label's) name fewer than 2 subjects, each real clip is its own group instead.
// Throws std::invalid_argument when a set has fewer than 2 usable clips.
RealismReport evaluate_realism(const MotionGenerator& generator, const std::vector<std::string>& classes,
                               const std::vector<MotionClip>& real, const std::vector<MotionClip>& synthetic,
                               const RealismOptions& options);

}  // namespace startle::motion
