// Forward kinematics of one NAO arm from its modified-DH chain: shoulder, elbow, wrist and
// hand points in the torso frame, plus each joint's axis and origin (for Jacobians).
#pragma once

#include <Eigen/Core>
#include <array>

#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

struct ArmPoints {
  Eigen::Vector3d shoulder, elbow, wrist, hand;
};

struct ArmFrames {
  ArmPoints points;
  std::array<Eigen::Vector3d, kArmJointCount> axes;     // unit rotation axis of each joint, torso frame
  std::array<Eigen::Vector3d, kArmJointCount> origins;  // a point on each axis
  Eigen::Matrix3d hand_rotation;                        // hand frame (x along the forearm) in the torso frame
};

ArmFrames arm_frames(const NaoModel& model, ArmSide side, const ArmAngles& q);
ArmPoints forward_kinematics(const NaoModel& model, ArmSide side, const ArmAngles& q);

}  // namespace startle::kinematics
