#include "core/kinematics/arm_retargeter.hpp"

#include <cmath>
#include <stdexcept>

namespace startle::kinematics {
namespace {

constexpr int kMaxRetimingRounds = 6;

std::vector<double> pose_row(const ArmsPose& p) {
  std::vector<double> row(p.left.begin(), p.left.end());
  row.insert(row.end(), p.right.begin(), p.right.end());
  return row;
}

ArmsPose row_pose(const std::vector<double>& row) {
  ArmsPose p;
  for (int j = 0; j < kArmJointCount; ++j) p.left[j] = row[j], p.right[j] = row[kArmJointCount + j];
  return p;
}

// Pushes every colliding frame out, each seeded by the (free) frame before it.
std::size_t resolve_frames(const NaoModel& model, const CollisionParams& params, TimedTrajectory& tr) {
  std::size_t adjusted = 0;
  ArmsPose previous;
  for (std::size_t k = 0; k < tr.angles.size(); ++k) {
    const CollisionResolution r = resolve_self_collision(model, row_pose(tr.angles[k]), params, k ? &previous : nullptr);
    if (r.adjusted) {
      ++adjusted;
      tr.angles[k] = pose_row(r.pose);
    }
    previous = r.pose;
  }
  return adjusted;
}

}  // namespace

const std::vector<std::string>& ArmRetargeter::joint_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (ArmSide s : kArmSides)
      for (const auto& j : NaoModel::arm_joint_names(s)) n.push_back(j);
    return n;
  }();
  return names;
}

ArmRetargeter::ArmRetargeter(const NaoModel& model, RetargetParams params) : model_(model), params_(params) {
  if (params_.smoothing_window < 1 || params_.smoothing_window % 2 == 0)
    throw std::invalid_argument("ArmRetargeter: smoothing_window must be a positive odd number");
  if (!(params_.velocity_fraction > 0 && params_.velocity_fraction <= 1))
    throw std::invalid_argument("ArmRetargeter: velocity_fraction must be in (0, 1]");
  if (in_self_collision(model_, limit_clamped_zero_pose(model_)))
    throw NaoModelError(model_.name() + ": the limit-clamped zero pose collides; check the collision capsules");
}

Eigen::Matrix3d ArmRetargeter::alignment_for(const std::vector<HumanArmFrame>& frames) const {
  if (!params_.align_to_shoulders || frames.empty()) return Eigen::Matrix3d::Identity();
  Eigen::Vector3d line = Eigen::Vector3d::Zero();
  for (const auto& f : frames)
    if ((f.l_shoulder - f.r_shoulder).allFinite()) line += f.l_shoulder - f.r_shoulder;
  return shoulder_alignment(mediapipe_to_torso_rotation() * line);
}

FrameSolution ArmRetargeter::solve_frame(const HumanArmFrame& frame, const Eigen::Matrix3d& alignment,
                                         const ArmsPose* previous) const {
  const HumanArmVectors human = human_link_vectors(frame, alignment);
  FrameSolution sol;
  ArmsPose ik_pose;
  for (ArmSide s : kArmSides) {
    const int i = static_cast<int>(s);
    const ArmLinkVectors robot = retarget_eq1(model_, s == ArmSide::left ? human.left : human.right);
    sol.targets[i] = {robot.upper.normalized(), robot.fore.normalized()};
    const ArmIkResult ik = solve_arm_ik(model_, s, sol.targets[i], params_.ik, previous ? &previous->arm(s) : nullptr);
    ik_pose.arm(s) = ik.q;
    sol.ik_reachable[i] = ik.reachable;
  }
  const CollisionResolution cr = resolve_self_collision(model_, ik_pose, params_.collision, previous);
  sol.pose = cr.pose;
  sol.collision_adjusted = cr.adjusted;
  for (ArmSide s : kArmSides) {
    const int i = static_cast<int>(s);
    const ArmTarget got = arm_directions(model_, s, sol.pose.arm(s));
    sol.error_rad[i] = std::max(angle_between(got.upper_dir, sol.targets[i].upper_dir),
                                angle_between(got.fore_dir, sol.targets[i].fore_dir));
  }
  return sol;
}

TimedTrajectory ArmRetargeter::retarget(const std::vector<HumanArmFrame>& frames, double fps,
                                        double control_period_s) const {
  RetargetReport unused;
  return retarget(frames, fps, control_period_s, unused);
}

TimedTrajectory ArmRetargeter::retarget(const std::vector<HumanArmFrame>& frames, double fps, double control_period_s,
                                        RetargetReport& report) const {
  if (!(std::isfinite(fps) && fps > 0 && fps <= 10000)) throw std::invalid_argument("retarget: fps must be in (0, 10000]");
  if (!(std::isfinite(control_period_s) && control_period_s >= 1e-4 && control_period_s <= 10))
    throw std::invalid_argument("retarget: control period must be in [0.0001, 10] s");
  if (frames.empty()) throw std::invalid_argument("retarget: no frames");
  report = {};
  report.frames = frames.size();

  const Eigen::Matrix3d alignment = alignment_for(frames);
  TimedTrajectory tr;
  tr.joint_names = joint_names();
  tr.times_s.reserve(frames.size());
  tr.angles.reserve(frames.size());
  ArmsPose previous;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    FrameSolution sol;
    try {
      sol = solve_frame(frames[k], alignment, k ? &previous : nullptr);
    } catch (const RetargetInputError& e) {
      throw RetargetInputError("frame " + std::to_string(k) + ": " + e.what());
    }
    if (!sol.reachable()) ++report.unreachable_frames;
    if (sol.collision_adjusted) ++report.collision_adjusted_frames;
    report.max_error_rad = std::max(report.max_error_rad, sol.max_error_rad());
    previous = sol.pose;
    tr.times_s.push_back(static_cast<double>(k) / fps);
    tr.angles.push_back(pose_row(sol.pose));
  }

  tr = resample(smooth(tr, params_.smoothing_window), control_period_s);
  report.collision_adjusted_frames += resolve_frames(model_, params_.collision, tr);

  // Only the too-fast intervals are stretched, so the rest keeps the human's pace; resampling
  // the stretched motion can move a sample into a capsule again, and pushing it out can speed a
  // step up, hence the rounds.
  const std::vector<double> vmax = max_velocities(model_, tr.joint_names);
  for (int round = 0; round < kMaxRetimingRounds; ++round) {
    const double ratio = velocity_ratio(tr, vmax);
    if (ratio <= (round == 0 ? params_.velocity_fraction : 1.0)) break;
    tr = resample(stretch_fast_intervals(tr, vmax, params_.velocity_fraction), control_period_s);
    report.collision_adjusted_frames += resolve_frames(model_, params_.collision, tr);
  }
  // Last resort (not seen in tests): stretch the grid itself rather than exceed a limit.
  const double ratio = velocity_ratio(tr, vmax);
  if (ratio > 1.0) tr = scale_time(tr, ratio);
  report.slowdown = tr.slowdown;
  return tr;
}

}  // namespace startle::kinematics
