#include "models/motion/fear_class_rule.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "models/motion/post_process.hpp"
#include "models/motion/reaction_onset.hpp"

namespace startle::motion {
namespace {

// Both wrists in the body frame (rows 0–2 left x,u,f; rows 3–5 right), in shoulder widths.
Eigen::MatrixXd body_frame_wrists(const MotionClip& clip, double* shoulder_width) {
  std::vector<double> widths;
  for (const auto& f : clip.frames) widths.push_back((f.l_shoulder - f.r_shoulder).norm());
  std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
  const double w = widths[widths.size() / 2];
  if (!(w >= 0.05)) throw std::invalid_argument("fear class rule: clip '" + clip.id + "' has shoulders under 5 cm apart");
  *shoulder_width = w;
  Eigen::MatrixXd m(6, static_cast<Eigen::Index>(clip.frames.size()));
  for (std::size_t t = 0; t < clip.frames.size(); ++t) {
    const auto& f = clip.frames[t];
    const Eigen::Vector3d mid = 0.5 * (f.l_shoulder + f.r_shoulder);
    int row = 0;
    for (const Eigen::Vector3d* wrist : {&f.l_wrist, &f.r_wrist}) {
      const Eigen::Vector3d p = (*wrist - mid) / w;
      m(row++, Eigen::Index(t)) = p.x();
      m(row++, Eigen::Index(t)) = -p.y();
      m(row++, Eigen::Index(t)) = -p.z();
    }
  }
  return m;
}

std::string decide(const FearClassVerdict& v, double moved_min, std::string* rule) {
  const Eigen::Vector3d& L = v.left_wrist;
  const Eigen::Vector3d& R = v.right_wrist;
  const bool both = v.left_moved > moved_min && v.right_moved > moved_min;
  const double u_lo = std::min(L.y(), R.y()), u_hi = std::max(L.y(), R.y());
  const double x_lo = std::min(std::abs(L.x()), std::abs(R.x())), x_hi = std::max(std::abs(L.x()), std::abs(R.x()));
  const double f_lo = std::min(L.z(), R.z()), f_hi = std::max(L.z(), R.z());
  const double x_mean = 0.5 * (std::abs(L.x()) + std::abs(R.x()));
  auto is = [&](const char* name, const char* why) {
    *rule = why;
    return std::string(name);
  };
  if (both && u_lo > 0.2 && x_mean > 0.9) return is("arms_flung_up", "both wrists up and far out");
  if (both && u_lo > 1.0) return is("arms_flung_up", "both wrists above the head");
  // Both hands at the sides of the head: on top of it or over the ears, told apart by their
  // mean height (one hand often sits higher than the other).
  if (both && u_lo > -0.35 && x_lo >= 0.3 && x_hi <= 0.9 && f_hi < 0.5) {
    if (0.5 * (L.y() + R.y()) > 0.25) return is("cover_head", "both wrists on the head");
    return is("cover_ears", "both wrists beside the head");
  }
  if (both && u_lo > -0.35 && u_hi <= 0.4 && x_hi < 0.3 && f_lo > 0.45) return is("hands_to_face", "both wrists before the face");
  if (both && u_lo > -0.9 && u_hi <= -0.25 && x_hi < 0.35 && f_lo > 0.25) return is("hands_to_chest", "both wrists at the chest");
  const bool left_higher = L.y() > R.y();
  const Eigen::Vector3d& hi = left_higher ? L : R;
  if (u_hi - u_lo > 0.5 && std::max(v.left_moved, v.right_moved) > moved_min && hi.y() > -0.35) {
    if (std::abs(hi.x()) < 0.45 && hi.z() > 0.3) return is("hand_to_mouth", "one wrist raised before the mouth");
    if (std::abs(hi.x()) >= 0.45 || hi.z() > 0.9) return is("shield_sound_side", "one arm raised out to a side");
  }
  if (std::max(v.left_moved, v.right_moved) <= moved_min) return is("", "no wrist moved far enough");
  return is("", "no rule matches the peak pose");
}

}  // namespace

FearClassVerdict classify_fear_motion(const MotionClip& clip, const FearClassRuleOptions& o) {
  if (clip.frames.size() < 2 || !(clip.fps > 0))
    throw std::invalid_argument("fear class rule: clip '" + clip.id + "' needs 2 frames and a positive rate");
  if (!(o.window_s > 0) || !(o.hold_fraction > 0 && o.hold_fraction <= 1) || !(o.moved_min > 0))
    throw std::invalid_argument("fear class rule: bad options");
  FearClassVerdict v;
  // Smoothed like the onset so one tracker spike is not a peak.
  const Eigen::MatrixXd w = gaussian_smooth(body_frame_wrists(clip, &v.shoulder_width_m), ReactionOnsetOptions{}.smooth_sigma_s * clip.fps);
  v.onset_s = reaction_onset_s(clip);
  const Eigen::Index n = w.cols();
  const Eigen::Index on = std::min<Eigen::Index>(std::lround(v.onset_s * clip.fps), n - 1);
  const Eigen::Index end = std::min<Eigen::Index>(n - 1, on + std::lround(o.window_s * clip.fps));
  const Eigen::VectorXd base = w.col(on);
  Eigen::VectorXd displacement(end - on + 1);
  for (Eigen::Index t = on; t <= end; ++t)
    displacement(t - on) = (w.block<3, 1>(0, t) - base.head<3>()).norm() + (w.block<3, 1>(3, t) - base.tail<3>()).norm();
  Eigen::Index peak_at = 0;
  const double peak = displacement.maxCoeff(&peak_at);
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(6);
  int held = 0;
  for (Eigen::Index i = 0; i < displacement.size(); ++i)
    if (displacement(i) >= o.hold_fraction * peak) {
      pose += w.col(on + i);
      ++held;
    }
  pose /= double(held);
  v.peak_s = double(on + peak_at) / clip.fps;
  v.left_wrist = pose.head<3>();
  v.right_wrist = pose.tail<3>();
  v.left_moved = (v.left_wrist - base.head<3>()).norm();
  v.right_moved = (v.right_wrist - base.tail<3>()).norm();
  v.fear_class = decide(v, o.moved_min, &v.rule);
  return v;
}

}  // namespace startle::motion
