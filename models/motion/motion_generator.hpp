// The fear-motion generator the fear module calls: one trained network per fear class,
// sampled autoregressively from a seed and post-processed into arm landmark frames.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/kinematics/human_arm_frame.hpp"
#include "models/motion/motion_network.hpp"
#include "models/motion/post_process.hpp"

namespace startle::motion {

struct SampleOptions {
  double temperature = 1.0;   // see SamplingParams for how τ scales α and σ
  double max_seconds = 10.0;  // generation stops here if progress never reaches 1
  double output_fps = 50.0;   // NAO's ALMotion cycle is 20 ms
  // false: seed with the first window of a random training demonstration; true: a rest pose
  // (that demonstration's first frame) held for the window, plus Gaussian noise.
  bool seed_from_rest = false;
  double rest_noise_m = 0.005;
  PostProcessOptions post;
};

struct MotionSample {
  double fps = 0;
  std::vector<kinematics::HumanArmFrame> frames;  // post-processed, MediaPipe convention, shoulders fixed
  std::string fear_class;
  std::uint64_t seed = 0;
};

class MotionGenerator {
 public:
  // Loads every <class>.motion file in models_dir (classes ordered by their "class_index").
  // Throws models::ModelFileError if the folder has none or a file is bad.
  static MotionGenerator load(const std::filesystem::path& models_dir);
  explicit MotionGenerator(std::vector<MotionNetwork> networks);

  const std::vector<std::string>& fear_classes() const { return classes_; }
  const MotionNetwork& network(const std::string& fear_class) const;

  // Same (class, seed, options) → the same motion. Throws std::invalid_argument for an
  // unknown class.
  MotionSample sample(const std::string& fear_class, std::uint64_t seed, const SampleOptions& options = {}) const;

  // The generated sequence before post-processing, in network frames (kCoordCount rows of
  // coordinates + progress, at network(fear_class).fps), plus the seed's shoulders.
  struct RawMotion {
    Eigen::MatrixXd features;
    Eigen::Vector3d l_shoulder, r_shoulder;
  };
  RawMotion sample_raw(const std::string& fear_class, std::uint64_t seed, const SampleOptions& options = {}) const;
  // Same, but seeded from a given raw feature window (kFeatureCount × window).
  RawMotion sample_raw_from(const std::string& fear_class, const Eigen::MatrixXd& seed_window, std::uint64_t seed,
                            const SampleOptions& options = {}) const;

 private:
  std::vector<MotionNetwork> networks_;
  std::vector<std::string> classes_;
};

// File name of a class's network inside a models folder.
std::filesystem::path motion_network_file(const std::filesystem::path& models_dir, const std::string& fear_class);

}  // namespace startle::motion
