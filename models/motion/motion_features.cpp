#include "models/motion/motion_features.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "models/motion/arm_features.hpp"
#include "models/motion/post_process.hpp"

namespace startle::motion {
namespace {

// Rows of sequence_coords: l_elbow 0–2, l_wrist 3–5, r_elbow 6–8, r_wrist 9–11.
constexpr int kLeftElbow = 0, kLeftWrist = 3, kRightElbow = 6, kRightWrist = 9;
constexpr std::array<double, 5> kTimePoints{0.0, 0.25, 0.5, 0.75, 1.0};
// Keep the logs finite for a motion that does not move at all (a held pose).
constexpr double kSpeedFloor = 1e-3, kJerkFloor = 1e-6;

Eigen::Vector3d point(const Eigen::MatrixXd& c, int row, Eigen::Index t) { return c.block<3, 1>(row, t); }

// Central differences inside, one-sided at the ends; speed of one 3-row point, per frame.
Eigen::VectorXd point_speed(const Eigen::MatrixXd& c, int row, double fps) {
  const Eigen::Index n = c.cols();
  Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
  if (n < 2) return s;
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Index a = std::max<Eigen::Index>(t - 1, 0), b = std::min<Eigen::Index>(t + 1, n - 1);
    s(t) = (point(c, row, b) - point(c, row, a)).norm() * fps / double(b - a);
  }
  return s;
}

double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::ArrayXd x = a.array() - a.mean(), y = b.array() - b.mean();
  const double sx = std::sqrt((x * x).sum()), sy = std::sqrt((y * y).sum());
  // Two still wrists carry no evidence either way.
  if (sx < 1e-9 || sy < 1e-9) return 0.0;
  return (x * y).sum() / (sx * sy);
}

double elbow_angle(const Eigen::MatrixXd& c, int elbow_row, int wrist_row, Eigen::Index t) {
  const Eigen::Vector3d to_shoulder = -point(c, elbow_row, t), to_wrist = point(c, wrist_row, t) - point(c, elbow_row, t);
  const double d = to_shoulder.norm() * to_wrist.norm();
  if (d < 1e-12) return std::numbers::pi;
  return std::acos(std::clamp(to_shoulder.dot(to_wrist) / d, -1.0, 1.0));
}

}  // namespace

const std::vector<std::string>& kinematic_feature_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const char* what : {"wrist_height", "wrist_reach"})
      for (double q : kTimePoints) n.push_back(std::string(what) + "_t" + std::to_string(int(std::lround(q * 100))));
    for (const char* s : {"log_peak_wrist_speed", "time_to_peak_s", "log_mean_squared_jerk", "wrist_mirror_distance",
                          "wrist_speed_correlation", "elbow_height_mean", "elbow_angle_mean"})
      n.push_back(s);
    return n;
  }();
  return names;
}

std::optional<Eigen::VectorXd> kinematic_features(const MotionClip& clip, const KinematicFeatureOptions& o) {
  if (!(o.fps > 0) || !(o.window_s > 0) || o.smooth_sigma_s < 0 || !(o.onset_fraction > 0 && o.onset_fraction < 1))
    throw std::invalid_argument("motion features: bad options");
  if (clip.frames.size() < 2 || !(clip.fps > 0)) return std::nullopt;
  Eigen::MatrixXd c = sequence_coords(clip.frames);
  if (!c.allFinite()) throw std::invalid_argument("motion features: clip '" + clip.id + "' has a non-finite coordinate");
  const Eigen::Vector2d bones = median_bone_lengths(c);
  if (bones(0) < 0.01 || bones(1) < 0.01)
    throw std::invalid_argument("motion features: clip '" + clip.id + "' has an arm segment shorter than 1 cm");
  c /= bones.sum();
  c = gaussian_smooth(resample_columns(c, clip.fps, o.fps), o.smooth_sigma_s * o.fps);

  const Eigen::VectorXd left_speed = point_speed(c, kLeftWrist, o.fps), right_speed = point_speed(c, kRightWrist, o.fps);
  const Eigen::VectorXd speed = left_speed.cwiseMax(right_speed);
  const double clip_peak = speed.maxCoeff();
  Eigen::Index onset = 0;
  while (onset < speed.size() && speed(onset) < o.onset_fraction * clip_peak) ++onset;
  const Eigen::Index span = static_cast<Eigen::Index>(std::lround(o.window_s * o.fps));
  if (onset + span >= c.cols()) return std::nullopt;
  const Eigen::MatrixXd w = c.middleCols(onset, span + 1);
  const Eigen::VectorXd wl = left_speed.segment(onset, span + 1), wr = right_speed.segment(onset, span + 1);
  const Eigen::VectorXd ws = speed.segment(onset, span + 1);

  Eigen::VectorXd f(static_cast<Eigen::Index>(kinematic_feature_names().size()));
  Eigen::Index k = 0;
  for (double q : kTimePoints) {
    const Eigen::Index t = std::lround(q * span);
    f(k++) = -0.5 * (w(kLeftWrist + 1, t) + w(kRightWrist + 1, t));
  }
  for (double q : kTimePoints) {
    const Eigen::Index t = std::lround(q * span);
    f(k++) = 0.5 * (point(w, kLeftWrist, t).norm() + point(w, kRightWrist, t).norm());
  }
  Eigen::Index peak_at = 0;
  const double peak = ws.maxCoeff(&peak_at);
  f(k++) = std::log(peak + kSpeedFloor);
  f(k++) = double(peak_at) / o.fps;

  double jerk2 = 0;
  for (Eigen::Index t = 0; t + 3 < w.cols(); ++t)
    for (int row : {kLeftWrist, kRightWrist}) {
      const Eigen::Vector3d j = (point(w, row, t + 3) - 3 * point(w, row, t + 2) + 3 * point(w, row, t + 1) - point(w, row, t)) *
                                (o.fps * o.fps * o.fps);
      jerk2 += j.squaredNorm();
    }
  f(k++) = std::log(jerk2 / (2.0 * double(w.cols() - 3)) + kJerkFloor);

  // The left arm mirrored onto the right (x = the subject's left flips sign) lies on the right
  // arm exactly when the two arms do the same thing.
  double mirror = 0, elbow_height = 0, angle = 0;
  for (Eigen::Index t = 0; t < w.cols(); ++t) {
    Eigen::Vector3d mirrored = point(w, kLeftWrist, t);
    mirrored.x() = -mirrored.x();
    mirror += (point(w, kRightWrist, t) - mirrored).norm();
    elbow_height += -0.5 * (w(kLeftElbow + 1, t) + w(kRightElbow + 1, t));
    angle += 0.5 * (elbow_angle(w, kLeftElbow, kLeftWrist, t) + elbow_angle(w, kRightElbow, kRightWrist, t));
  }
  const double n = double(w.cols());
  f(k++) = mirror / n;
  f(k++) = correlation(wl, wr);
  f(k++) = elbow_height / n;
  f(k++) = angle / n;
  return f;
}

FeatureTable kinematic_feature_table(const std::vector<MotionClip>& clips, const KinematicFeatureOptions& options) {
  FeatureTable table;
  std::vector<Eigen::VectorXd> rows;
  for (const auto& clip : clips) {
    auto f = kinematic_features(clip, options);
    if (!f) {
      ++table.skipped;
      continue;
    }
    rows.push_back(std::move(*f));
    table.subjects.push_back(clip.subject);
    table.fear_classes.push_back(clip.fear_class);
  }
  table.rows.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(kinematic_feature_names().size()));
  for (std::size_t i = 0; i < rows.size(); ++i) table.rows.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  return table;
}

}  // namespace startle::motion
