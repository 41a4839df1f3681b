// Shared helpers of the kinematics tests: an independent URDF-style forward kinematics
// (joint axes Y, Z, X, Z, X as in nao.md §1.2) to check the DH implementation against.
#pragma once

#include <Eigen/Geometry>

#include "core/kinematics/arm_fk.hpp"
#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics::test {

inline Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double a) { return Eigen::AngleAxisd(a, axis).toRotationMatrix(); }

inline ArmPoints urdf_fk(const NaoModel& m, ArmSide side, const ArmAngles& q) {
  const double s = NaoModel::side_sign(side);
  const NaoLengths& l = m.lengths();
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  ArmPoints p;
  p.shoulder = Eigen::Vector3d(0, s * l.shoulder_offset_y, l.shoulder_offset_z);
  const Eigen::Matrix3d r1 = rot(Y, q[0]) * rot(Z, q[1]);
  p.elbow = p.shoulder + r1 * Eigen::Vector3d(l.upper_arm_length, s * l.elbow_offset_y, 0);
  const Eigen::Matrix3d r2 = r1 * rot(X, q[2]) * rot(Z, q[3]);
  p.wrist = p.elbow + r2 * Eigen::Vector3d(l.lower_arm_length, 0, 0);
  p.hand = p.wrist + r2 * rot(X, q[4]) * Eigen::Vector3d(l.hand_offset_x, 0, -l.hand_offset_z);
  return p;
}

}  // namespace startle::kinematics::test
