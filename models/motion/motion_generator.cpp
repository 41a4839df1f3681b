#include "models/motion/motion_generator.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "models/common/tensor_archive.hpp"
#include "models/motion/arm_features.hpp"

namespace startle::motion {

std::filesystem::path motion_network_file(const std::filesystem::path& models_dir, const std::string& fear_class) {
  return models_dir / (fear_class + ".motion");
}

MotionGenerator MotionGenerator::load(const std::filesystem::path& models_dir) {
  if (!std::filesystem::is_directory(models_dir)) throw models::ModelFileError(models_dir.string(), "not a directory");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(models_dir))
    if (e.is_regular_file() && e.path().extension() == ".motion") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw models::ModelFileError(models_dir.string(), "no *.motion networks");
  std::vector<MotionNetwork> nets;
  for (const auto& f : files) nets.push_back(load_motion_network(f));
  std::stable_sort(nets.begin(), nets.end(), [](const MotionNetwork& a, const MotionNetwork& b) {
    return a.info.value("class_index", 1000) < b.info.value("class_index", 1000);
  });
  return MotionGenerator(std::move(nets));
}

MotionGenerator::MotionGenerator(std::vector<MotionNetwork> networks) : networks_(std::move(networks)) {
  for (const auto& n : networks_) {
    if (std::find(classes_.begin(), classes_.end(), n.fear_class) != classes_.end())
      throw std::invalid_argument("motion generator: two networks for class '" + n.fear_class + "'");
    if (n.seed_windows.empty()) throw std::invalid_argument("motion generator: network without seed windows");
    classes_.push_back(n.fear_class);
  }
}

const MotionNetwork& MotionGenerator::network(const std::string& fear_class) const {
  for (const auto& n : networks_)
    if (n.fear_class == fear_class) return n;
  throw std::invalid_argument("motion generator: unknown fear class '" + fear_class + "'");
}

MotionGenerator::RawMotion MotionGenerator::sample_raw_from(const std::string& fear_class, const Eigen::MatrixXd& seed_window,
                                                            std::uint64_t seed, const SampleOptions& o) const {
  const MotionNetwork& net = network(fear_class);
  std::mt19937_64 rng(seed);
  SamplingParams p;
  p.temperature = o.temperature;
  p.max_frames = static_cast<int>(std::clamp(o.max_seconds, 0.0, 120.0) * net.fps) + 1;
  RawMotion raw;
  raw.features = net.denormalise(generate_normalised(net, net.normalise(seed_window), p, rng));
  raw.l_shoulder = net.seed_l_shoulder.front();
  raw.r_shoulder = net.seed_r_shoulder.front();
  return raw;
}

MotionGenerator::RawMotion MotionGenerator::sample_raw(const std::string& fear_class, std::uint64_t seed,
                                                       const SampleOptions& o) const {
  const MotionNetwork& net = network(fear_class);
  std::mt19937_64 rng(seed);
  const std::size_t which = std::uniform_int_distribution<std::size_t>(0, net.seed_windows.size() - 1)(rng);
  Eigen::MatrixXd window = net.seed_windows[which].cast<double>();
  if (o.seed_from_rest) {
    std::normal_distribution<double> noise(0.0, o.rest_noise_m);
    for (Eigen::Index t = 0; t < window.cols(); ++t)
      for (int d = 0; d < kCoordCount; ++d) window(d, t) = window(d, 0) + noise(rng);
  }
  RawMotion raw = sample_raw_from(fear_class, window, rng(), o);
  raw.l_shoulder = net.seed_l_shoulder[which];
  raw.r_shoulder = net.seed_r_shoulder[which];
  return raw;
}

MotionSample MotionGenerator::sample(const std::string& fear_class, std::uint64_t seed, const SampleOptions& o) const {
  const MotionNetwork& net = network(fear_class);
  const RawMotion raw = sample_raw(fear_class, seed, o);
  const Eigen::MatrixXd coords = post_process(raw.features.topRows(kCoordCount), net.fps, o.output_fps, o.post);
  MotionSample s;
  s.fps = o.output_fps;
  s.frames = frames_from_coords(coords, raw.l_shoulder, raw.r_shoulder);
  s.fear_class = fear_class;
  s.seed = seed;
  return s;
}

}  // namespace startle::motion
