// Maps human arm landmarks from the MediaPipe world frame (x image-right, y down, z away from
// the camera, subject facing the camera) into NAO's torso frame (x forward, y left, z up) and
// applies the paper's Eq. 1: each robot link keeps the human link's direction, robot length.
#pragma once

#include <Eigen/Core>
#include <stdexcept>

#include "core/kinematics/human_arm_frame.hpp"
#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

class RetargetInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The subject faces the camera, so their forward is −z, their left is the image's right (+x)
// and up is −y.
Eigen::Matrix3d mediapipe_to_torso_rotation();

// A rotation about the torso's vertical axis that turns the subject's shoulder line (right →
// left shoulder, already in torso axes) onto +y, for subjects not squarely facing the camera.
// Identity when the shoulder line is (nearly) vertical.
Eigen::Matrix3d shoulder_alignment(const Eigen::Vector3d& right_to_left_shoulder_torso);

// Upper-arm (shoulder→elbow) and forearm (elbow→wrist) vectors of one arm, torso axes, metres.
struct ArmLinkVectors {
  Eigen::Vector3d upper = Eigen::Vector3d::Zero();
  Eigen::Vector3d fore = Eigen::Vector3d::Zero();
};

struct HumanArmVectors {
  ArmLinkVectors left, right;  // the subject's left (MediaPipe 11/13/15) drives NAO's left arm
};

// Human link vectors in torso axes; `alignment` is applied after the MediaPipe rotation.
// Throws RetargetInputError for non-finite landmarks or links shorter than 1 mm.
HumanArmVectors human_link_vectors(const HumanArmFrame& frame, const Eigen::Matrix3d& alignment);

// Eq. 1: V_robot,i = |V_robot,i| / |V_human,i| · V_human,i for the upper arm (shoulder→elbow,
// including ElbowOffsetY: √(UpperArmLength² + ElbowOffsetY²)) and forearm (LowerArmLength).
ArmLinkVectors retarget_eq1(const NaoModel& model, const ArmLinkVectors& human);

// Robot link lengths used by Eq. 1.
double robot_upper_arm_length(const NaoModel& model);
double robot_forearm_length(const NaoModel& model);

// The inverse of the frame mapping for one point (tests and synthetic data): torso → MediaPipe.
Eigen::Vector3d torso_to_mediapipe(const Eigen::Vector3d& torso_point);

}  // namespace startle::kinematics
