#include "core/kinematics/frame_mapping.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <string>

namespace startle::kinematics {
namespace {

constexpr double kMinHumanLinkM = 1e-3;

Eigen::Vector3d checked_link(const Eigen::Vector3d& from, const Eigen::Vector3d& to, const char* what) {
  if (!from.allFinite() || !to.allFinite()) throw RetargetInputError(std::string(what) + ": non-finite landmark");
  Eigen::Vector3d v = to - from;
  if (v.norm() < kMinHumanLinkM)
    throw RetargetInputError(std::string(what) + ": link shorter than 1 mm (" + std::to_string(v.norm()) + " m)");
  return v;
}

}  // namespace

Eigen::Matrix3d mediapipe_to_torso_rotation() {
  Eigen::Matrix3d m;
  m << 0, 0, -1,  // torso x (forward) = −z_mp (towards the camera)
      1, 0, 0,    // torso y (left)    = +x_mp (the subject's left is the image's right)
      0, -1, 0;   // torso z (up)      = −y_mp
  return m;
}

Eigen::Matrix3d shoulder_alignment(const Eigen::Vector3d& v) {
  const double horizontal = std::hypot(v.x(), v.y());
  if (!v.allFinite() || horizontal < 1e-6) return Eigen::Matrix3d::Identity();
  const double yaw = std::atan2(v.y(), v.x());  // angle of the shoulder line from +x
  return Eigen::AngleAxisd(std::numbers::pi / 2 - yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

HumanArmVectors human_link_vectors(const HumanArmFrame& f, const Eigen::Matrix3d& alignment) {
  const Eigen::Matrix3d R = alignment * mediapipe_to_torso_rotation();
  HumanArmVectors h;
  h.left.upper = R * checked_link(f.l_shoulder, f.l_elbow, "left upper arm");
  h.left.fore = R * checked_link(f.l_elbow, f.l_wrist, "left forearm");
  h.right.upper = R * checked_link(f.r_shoulder, f.r_elbow, "right upper arm");
  h.right.fore = R * checked_link(f.r_elbow, f.r_wrist, "right forearm");
  return h;
}

double robot_upper_arm_length(const NaoModel& model) {
  return std::hypot(model.lengths().upper_arm_length, model.lengths().elbow_offset_y);
}

double robot_forearm_length(const NaoModel& model) { return model.lengths().lower_arm_length; }

ArmLinkVectors retarget_eq1(const NaoModel& model, const ArmLinkVectors& human) {
  return {robot_upper_arm_length(model) / human.upper.norm() * human.upper,
          robot_forearm_length(model) / human.fore.norm() * human.fore};
}

Eigen::Vector3d torso_to_mediapipe(const Eigen::Vector3d& p) { return mediapipe_to_torso_rotation().transpose() * p; }

}  // namespace startle::kinematics
