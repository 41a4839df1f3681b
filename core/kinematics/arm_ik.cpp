#include "core/kinematics/arm_ik.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/kinematics/arm_fk.hpp"

namespace startle::kinematics {
namespace {

constexpr int kDirJoints = 4;  // WristYaw does not move the upper arm or forearm direction
constexpr double kUndefinedNorm = 1e-12;

double wrap_pi(double a) { return std::remainder(a, 2 * std::numbers::pi); }

Eigen::Vector3d unit_or_throw(const Eigen::Vector3d& v, const char* what) {
  const double n = v.norm();
  if (!v.allFinite() || n < kUndefinedNorm) throw std::invalid_argument(std::string("arm IK: ") + what + " is zero or not finite");
  return v / n;
}

// Near a straight elbow the fallback also pulls ElbowYaw towards the blended previous value,
// so the least-squares solution cannot flip it in one frame where directions barely care.
struct YawAnchor {
  double yaw = 0;
  double weight = 0;
};

struct Residual {
  Eigen::Matrix<double, 7, 1> r;
  Eigen::Matrix<double, 7, kDirJoints> J;
  double cost() const { return 0.5 * r.squaredNorm(); }
};

Residual residual(const NaoModel& model, ArmSide side, const ArmAngles& q, const ArmTarget& t,
                  const YawAnchor& anchor) {
  const ArmFrames f = arm_frames(model, side, q);
  const Eigen::Vector3d u = (f.points.elbow - f.points.shoulder).normalized();
  const Eigen::Vector3d v = (f.points.wrist - f.points.elbow).normalized();
  Residual res;
  res.r << u - t.upper_dir, v - t.fore_dir, anchor.weight * (q[kElbowYaw] - anchor.yaw);
  res.J.setZero();
  res.J(6, kElbowYaw) = anchor.weight;
  for (int j = 0; j < kDirJoints; ++j) {
    // A direction downstream of joint j turns with it: d/dq_j = axis_j × direction.
    if (j <= kShoulderRoll) res.J.block<3, 1>(0, j) = f.axes[j].cross(u);
    res.J.block<3, 1>(3, j) = f.axes[j].cross(v);
  }
  return res;
}

ArmAngles clamp_to_limits(const NaoModel& model, ArmSide side, ArmAngles q) {
  for (int i = 0; i < kArmJointCount; ++i) q[i] = model.arm_joint(side, i).clamp(q[i]);
  return q;
}

// Projected Levenberg–Marquardt over the four direction joints: joints pinned at a bound whose
// gradient points outward are frozen for the step (an active set), so limits stay hard.
ArmAngles damped_least_squares(const NaoModel& model, ArmSide side, const ArmTarget& t, ArmAngles q,
                               const IkParams& p, const YawAnchor& anchor) {
  Residual res = residual(model, side, q, t, anchor);
  double cost = res.cost();
  double lambda = p.initial_damping;
  for (int it = 0; it < p.max_iterations; ++it) {
    const Eigen::Matrix<double, kDirJoints, 1> g = res.J.transpose() * res.r;
    Eigen::Matrix<double, kDirJoints, kDirJoints> H = res.J.transpose() * res.J;
    std::array<bool, kDirJoints> free{};
    double gnorm = 0;
    for (int j = 0; j < kDirJoints; ++j) {
      const JointInfo& ji = model.arm_joint(side, j);
      const bool at_min = q[j] <= ji.min_rad && g[j] > 0;
      const bool at_max = q[j] >= ji.max_rad && g[j] < 0;
      free[j] = !(at_min || at_max);
      if (free[j]) gnorm = std::max(gnorm, std::abs(g[j]));
    }
    if (gnorm < p.gradient_tolerance) break;
    bool accepted = false;
    while (!accepted && lambda < 1e8) {
      Eigen::Matrix<double, kDirJoints, kDirJoints> A = H;
      Eigen::Matrix<double, kDirJoints, 1> b = -g;
      for (int j = 0; j < kDirJoints; ++j) {
        A(j, j) += lambda * (H(j, j) + 1e-9);
        if (!free[j]) {
          A.row(j).setZero();
          A.col(j).setZero();
          A(j, j) = 1;
          b[j] = 0;
        }
      }
      const Eigen::Matrix<double, kDirJoints, 1> step = A.ldlt().solve(b);
      ArmAngles trial = q;
      for (int j = 0; j < kDirJoints; ++j) trial[j] += step[j];
      trial = clamp_to_limits(model, side, trial);
      Residual next = residual(model, side, trial, t, anchor);
      if (next.cost() < cost) {
        const double gain = cost - next.cost();
        q = trial, res = next, cost = next.cost();
        lambda = std::max(lambda / 3, 1e-12);
        accepted = true;
        if (gain <= 1e-10 * cost + 1e-20) it = p.max_iterations;  // converged
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) break;
  }
  return q;
}

}  // namespace

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

bool within_limits(const NaoModel& model, ArmSide side, const ArmAngles& q, double tol) {
  for (int i = 0; i < kArmJointCount; ++i)
    if (!model.arm_joint(side, i).contains(q[i], tol)) return false;
  return true;
}

ArmTarget arm_directions(const NaoModel& model, ArmSide side, const ArmAngles& q) {
  const ArmPoints p = forward_kinematics(model, side, q);
  return {(p.elbow - p.shoulder).normalized(), (p.wrist - p.elbow).normalized()};
}

ArmAngles analytic_arm_ik(const NaoModel& model, ArmSide side, const ArmTarget& target, const ArmAngles* previous,
                          const IkParams& params) {
  const double s = NaoModel::side_sign(side);
  const NaoLengths& l = model.lengths();
  const Eigen::Vector3d du = unit_or_throw(target.upper_dir, "upper-arm target");
  const Eigen::Vector3d df = unit_or_throw(target.fore_dir, "forearm target");
  ArmAngles q{};
  // Upper arm: Ry(pitch)·Rz(roll) turns the bicep vector (UpperArmLength, ±ElbowOffsetY, 0),
  // which sits at angle phi from the bicep x axis, onto du.
  const double phi = std::atan2(s * l.elbow_offset_y, l.upper_arm_length);
  const double h = std::hypot(du.x(), du.z());
  q[kShoulderRoll] = std::atan2(du.y(), h) - phi;
  q[kShoulderPitch] = h > kUndefinedNorm ? std::atan2(-du.z(), du.x()) : (previous ? (*previous)[kShoulderPitch] : 0.0);
  // Forearm in the bicep frame: Rx(yaw)·Rz(roll)·x = (cos r, sin r cos y, sin r sin y).
  const double cp = std::cos(q[kShoulderPitch]), sp = std::sin(q[kShoulderPitch]);
  const double cr = std::cos(q[kShoulderRoll]), sr = std::sin(q[kShoulderRoll]);
  Eigen::Matrix3d Ry, Rz;
  Ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  Rz << cr, -sr, 0, sr, cr, 0, 0, 0, 1;
  const Eigen::Vector3d fl = (Ry * Rz).transpose() * df;
  const double rho = std::hypot(fl.y(), fl.z());
  // The left ElbowRoll is negative (sin < 0), the right one positive.
  q[kElbowRoll] = -s * std::atan2(rho, fl.x());
  const double prev_yaw = previous ? (*previous)[kElbowYaw] : 0.0;
  double yaw = rho > kUndefinedNorm ? std::atan2(-s * fl.z(), -s * fl.y()) : prev_yaw;
  if (previous && params.elbow_singular_band_rad > 0) {
    const double band = std::sin(params.elbow_singular_band_rad);
    const double w = std::min(1.0, (rho / band) * (rho / band));
    yaw = prev_yaw + w * wrap_pi(yaw - prev_yaw);
  }
  q[kElbowYaw] = yaw;
  q[kWristYaw] = params.wrist_yaw_rad;
  return q;
}

ArmIkResult solve_arm_ik(const NaoModel& model, ArmSide side, const ArmTarget& target_in, const IkParams& params,
                         const ArmAngles* previous) {
  const ArmTarget target{unit_or_throw(target_in.upper_dir, "upper-arm target"),
                         unit_or_throw(target_in.fore_dir, "forearm target")};
  ArmIkResult out;
  const ArmAngles exact = analytic_arm_ik(model, side, target, nullptr, params);
  out.reachable = within_limits(model, side, exact);
  ArmAngles q = previous ? analytic_arm_ik(model, side, target, previous, params) : exact;
  if (within_limits(model, side, q)) {
    out.q = q;
  } else {
    out.used_fallback = true;
    YawAnchor anchor;
    if (previous && params.elbow_singular_band_rad > 0) {
      // Same weight as the blending: full pull on a straight arm, none outside the band.
      // q's ElbowRoll is the exact one (blending only touches ElbowYaw).
      const double rho = std::sin(std::min(std::abs(q[kElbowRoll]), std::numbers::pi / 2));
      const double w = std::min(1.0, std::pow(rho / std::sin(params.elbow_singular_band_rad), 2));
      anchor = {q[kElbowYaw], (1 - w) * std::sin(params.elbow_singular_band_rad)};
    }
    ArmAngles best = damped_least_squares(model, side, target, clamp_to_limits(model, side, q), params, anchor);
    double best_cost = residual(model, side, best, target, anchor).cost();
    if (previous) {
      const ArmAngles alt =
          damped_least_squares(model, side, target, clamp_to_limits(model, side, *previous), params, anchor);
      const double c = residual(model, side, alt, target, anchor).cost();
      if (c < best_cost) best = alt, best_cost = c;
    }
    best[kWristYaw] = model.arm_joint(side, kWristYaw).clamp(params.wrist_yaw_rad);
    out.q = best;
  }
  const ArmTarget got = arm_directions(model, side, out.q);
  out.upper_error_rad = angle_between(got.upper_dir, target.upper_dir);
  out.fore_error_rad = angle_between(got.fore_dir, target.fore_dir);
  return out;
}

}  // namespace startle::kinematics
