// Scores one fear-class network against real demonstrations: held-out NLL per frame, progress
// (end-time) error, DTW realism and diversity ratios, identical generated pairs, and a plot.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "models/motion/motion_clip.hpp"
#include "models/motion/motion_generator.hpp"

namespace startle::motion {

struct MotionEvalOptions {
  int samples = 20;                 // generated motions per class
  std::filesystem::path plot_dir;   // empty = no plot
  SampleOptions sample;             // temperature etc.; output_fps is overridden by the net's rate
  std::uint64_t seed = 1000;        // generated motion i uses seed + i
};

struct ClassEvalResult {
  double nll = 0;               // mean held-out NLL per predicted frame (normalised features, nats)
  double progress_error = 0;    // mean |generated end − true end| in seconds, seeded by each held-out demo
  double realism_ratio = 0;     // mean DTW generated→nearest held-out / mean DTW held-out→nearest other held-out
  double diversity_ratio = 0;   // mean pairwise DTW among generated / among held-out
  int identical_pairs = 0;      // generated pairs that are exactly equal
  std::size_t heldout = 0;      // held-out demonstrations used
  double realism_generated = 0, realism_real = 0, diversity_generated = 0, diversity_real = 0;
  std::filesystem::path plot;
};

// `clips` are the demonstrations of this class; those listed as the network's validation split
// are used (all of them if fewer than 2 are listed, e.g. a freshly generated test set).
ClassEvalResult evaluate_motion_class(const MotionGenerator& generator, const std::string& fear_class,
                                      const std::vector<MotionClip>& clips, const MotionEvalOptions& options);

}  // namespace startle::motion
