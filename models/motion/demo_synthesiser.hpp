// Synthetic fear-reaction demonstrations (the paper's recordings are not public): a two-arm
// human model with keyframe poses per fear class, human startle timing, minimum-jerk motion,
// per-demonstration variation, physiological tremor and MediaPipe-like measurement noise.
// This is data generation for training and evaluation, not part of the model.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "models/motion/motion_clip.hpp"

namespace startle::motion {

struct BodySize {
  std::string subject;
  double upper_arm_m = 0.30;
  double forearm_m = 0.25;
  double shoulder_half_width_m = 0.18;
  double shoulder_height_m = 0.50;  // above the hip midpoint (MediaPipe world origin)
};

// Two "subjects" of different size, like the paper's two performers.
std::vector<BodySize> default_bodies();

// The fear classes the synthesiser has keyframes for (the config names the same seven).
const std::vector<std::string>& synthesiser_classes();

struct SynthOptions {
  int demos_per_class = 40;
  double fps = 30.0;  // a camera's rate; training resamples to the model's rate
  std::uint64_t seed = 1;
  std::vector<BodySize> bodies = default_bodies();
};

// One demonstration; deterministic in (fear_class, body, seed). Throws std::invalid_argument
// for an unknown class.
MotionClip synthesise_demo(const std::string& fear_class, const BodySize& body, std::uint64_t seed, double fps);

// demos_per_class clips per class, subjects alternating; clip ids are "<class>_<NNN>".
std::vector<MotionClip> synthesise_dataset(const std::vector<std::string>& classes, const SynthOptions& options);

}  // namespace startle::motion
