#include "core/kinematics/arm_fk.hpp"

#include <cmath>

namespace startle::kinematics {
namespace {

// Modified DH: RotX(alpha)·TransX(a)·RotZ(theta)·TransZ(d), applied to (R, p) in place. The
// rotations act on R's columns directly (this runs in every IK and collision iteration).
void apply_dh(Eigen::Matrix3d& R, Eigen::Vector3d& p, const DhRow& row, double theta) {
  const double ca = row.cos_alpha, sa = row.sin_alpha;
  const Eigen::Vector3d c1 = R.col(1), c2 = R.col(2);
  R.col(1) = ca * c1 + sa * c2;
  R.col(2) = ca * c2 - sa * c1;
  p += R.col(0) * row.a;
  const double ct = std::cos(theta), st = std::sin(theta);
  const Eigen::Vector3d c0 = R.col(0), d1 = R.col(1);
  R.col(0) = ct * c0 + st * d1;
  R.col(1) = ct * d1 - st * c0;
  p += R.col(2) * row.d;
}

}  // namespace

ArmFrames arm_frames(const NaoModel& model, ArmSide side, const ArmAngles& q) {
  const ArmChain& c = model.chain(side);
  ArmFrames f;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = c.base;
  f.points.shoulder = c.base;
  for (int i = 0; i < kArmJointCount; ++i) {
    apply_dh(R, p, c.dh[i], q[i] + c.dh[i].theta_offset);
    f.axes[i] = R.col(2);
    f.origins[i] = p;
    if (i == kElbowYaw) f.points.elbow = p;
  }
  f.hand_rotation = R * c.end_rotation;
  f.points.wrist = p + f.hand_rotation.col(0) * c.wrist_x;
  f.points.hand = p + f.hand_rotation * c.hand_point;
  // WristYaw turns about the forearm; its origin is the wrist (the DH frame keeps the elbow).
  f.origins[kWristYaw] = f.points.wrist;
  return f;
}

ArmPoints forward_kinematics(const NaoModel& model, ArmSide side, const ArmAngles& q) {
  return arm_frames(model, side, q).points;
}

}  // namespace startle::kinematics
