#include "models/motion/motion_eval.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "models/motion/arm_features.hpp"
#include "models/motion/dtw.hpp"
#include "models/motion/motion_plot.hpp"

namespace startle::motion {
namespace {

double mean_nearest(const std::vector<Eigen::MatrixXd>& from, const std::vector<Eigen::MatrixXd>& to, bool skip_same) {
  double total = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < to.size(); ++j) {
      if (skip_same && i == j) continue;
      best = std::min(best, dtw_distance(from[i], to[j]));
    }
    total += best;
  }
  return total / double(from.size());
}

double mean_pairwise(const std::vector<Eigen::MatrixXd>& m) {
  double total = 0;
  int count = 0;
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = i + 1; j < m.size(); ++j, ++count) total += dtw_distance(m[i], m[j]);
  return count ? total / count : 0.0;
}

}  // namespace

ClassEvalResult evaluate_motion_class(const MotionGenerator& gen, const std::string& fear_class,
                                      const std::vector<MotionClip>& clips, const MotionEvalOptions& o) {
  const MotionNetwork& net = gen.network(fear_class);
  if (o.samples < 2 || o.samples > 1000) throw std::invalid_argument("eval: samples must be in [2, 1000]");
  std::set<std::string> val_ids;
  if (net.info.contains("validation_ids"))
    for (const auto& id : net.info["validation_ids"]) val_ids.insert(id.get<std::string>());
  std::vector<const MotionClip*> held;
  for (const auto& c : clips)
    if (c.fear_class == fear_class && val_ids.count(c.id)) held.push_back(&c);
  if (held.size() < 2) {
    held.clear();
    for (const auto& c : clips)
      if (c.fear_class == fear_class) held.push_back(&c);
  }
  if (held.size() < 2) throw std::invalid_argument("eval: need at least 2 demonstrations of '" + fear_class + "'");

  ClassEvalResult r;
  r.heldout = held.size();
  std::vector<Eigen::MatrixXd> real_features, real_coords;
  for (const auto* c : held) {
    const MotionClip rc = resample_clip(*c, net.fps);
    real_features.push_back(sequence_features(rc.frames));
    real_coords.push_back(real_features.back().topRows(kCoordCount));
  }
  r.nll = mean_window_nll(net, real_features);

  SampleOptions so = o.sample;
  so.output_fps = net.fps;
  const int T = net.shape.window;
  double progress_total = 0;
  int progress_count = 0;
  for (std::size_t i = 0; i < real_features.size(); ++i) {
    if (real_features[i].cols() <= T) continue;
    const auto raw = gen.sample_raw_from(fear_class, real_features[i].leftCols(T), o.seed + 500 + i, so);
    const double generated_end = (raw.features.cols() - 1) / net.fps;
    const double true_end = (real_features[i].cols() - 1) / net.fps;
    progress_total += std::abs(generated_end - true_end);
    ++progress_count;
  }
  r.progress_error = progress_count ? progress_total / progress_count : std::nan("");

  std::vector<Eigen::MatrixXd> generated;
  for (int i = 0; i < o.samples; ++i) {
    const auto raw = gen.sample_raw(fear_class, o.seed + static_cast<std::uint64_t>(i), so);
    generated.push_back(post_process(raw.features.topRows(kCoordCount), net.fps, net.fps, so.post));
  }
  for (std::size_t i = 0; i < generated.size(); ++i)
    for (std::size_t j = i + 1; j < generated.size(); ++j)
      if (generated[i].cols() == generated[j].cols() && generated[i] == generated[j]) ++r.identical_pairs;

  r.realism_generated = mean_nearest(generated, real_coords, false);
  r.realism_real = mean_nearest(real_coords, real_coords, true);
  r.realism_ratio = r.realism_generated / r.realism_real;
  r.diversity_generated = mean_pairwise(generated);
  r.diversity_real = mean_pairwise(real_coords);
  r.diversity_ratio = r.diversity_generated / r.diversity_real;

  if (!o.plot_dir.empty()) {
    PlotSeries s;
    s.fps = net.fps;
    s.title = fear_class + ": right wrist height, real vs generated";
    s.y_label = "right wrist height above shoulder [m]";
    constexpr int kRightWristY = 10;  // MediaPipe y points down: height = -y
    for (const auto& m : real_coords) s.real.push_back(-m.row(kRightWristY).transpose());
    for (const auto& m : generated) s.generated.push_back(-m.row(kRightWristY).transpose());
    r.plot = o.plot_dir / ("motion_" + fear_class + ".png");
    write_overlay_plot(r.plot, s);
  }
  return r;
}

}  // namespace startle::motion
