// NaoModel: the read-only description of NAO's arms and head (link lengths, modified-DH chains,
// joint limits, velocity limits, the HeadYaw→HeadPitch table, collision capsules). Algorithms
// take every robot number from here; the numbers come from a model file (config/nao_v5.json).
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace startle::kinematics {

class NaoModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ArmSide { left = 0, right = 1 };
inline constexpr std::array<ArmSide, 2> kArmSides{ArmSide::left, ArmSide::right};
inline constexpr int kArmJointCount = 5;  // ShoulderPitch, ShoulderRoll, ElbowYaw, ElbowRoll, WristYaw
using ArmAngles = std::array<double, kArmJointCount>;

// Indices into ArmAngles.
enum ArmJoint : int { kShoulderPitch = 0, kShoulderRoll = 1, kElbowYaw = 2, kElbowRoll = 3, kWristYaw = 4 };

struct JointInfo {
  std::string name;
  double min_rad = 0;
  double max_rad = 0;
  double max_velocity_rad_s = 0;
  double clamp(double q) const { return q < min_rad ? min_rad : (q > max_rad ? max_rad : q); }
  bool contains(double q, double tol = 0) const { return q >= min_rad - tol && q <= max_rad + tol; }
};

// Link lengths of the H25 V3.3+ arm and neck (metres), named as in Aldebaran's link table.
struct NaoLengths {
  double neck_offset_z = 0;
  double shoulder_offset_y = 0;
  double shoulder_offset_z = 0;
  double upper_arm_length = 0;
  double elbow_offset_y = 0;
  double lower_arm_length = 0;
  double hand_offset_x = 0;
  double hand_offset_z = 0;
};

// One row of a modified (Craig) DH table: RotX(alpha)·TransX(a)·RotZ(theta + theta_offset)·TransZ(d).
struct DhRow {
  double a = 0, alpha = 0, d = 0, theta_offset = 0;
  double cos_alpha = 1, sin_alpha = 0;  // cached by NaoModel
};

// The kinematic chain of one arm in the torso frame (x forward, y left, z up).
struct ArmChain {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();  // torso → shoulder
  std::array<DhRow, kArmJointCount> dh{};
  Eigen::Matrix3d end_rotation = Eigen::Matrix3d::Identity();  // DH frame 5 → hand frame (x along the forearm)
  double wrist_x = 0;  // elbow → wrist along the hand frame's x
  Eigen::Vector3d hand_point = Eigen::Vector3d::Zero();  // elbow → hand end-effector, hand frame
};

// A static capsule of the robot's body, torso frame. `part` is "head" or "torso": upper arms are
// only checked against head parts (the shoulder joint sits inside the torso's outline).
struct BodyCapsule {
  std::string name;
  std::string part;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0;
};

struct ArmRadii {
  double upper_arm = 0, forearm = 0, hand = 0;
};

struct HeadPitchRow {
  double yaw_rad = 0, pitch_min_rad = 0, pitch_max_rad = 0;
};

// Everything a model file holds, in SI units, before the chains are derived.
struct NaoModelSpec {
  std::string name;
  NaoLengths lengths;
  std::vector<JointInfo> joints;  // exactly the 12 joints of joint_names(), any order
  std::vector<HeadPitchRow> head_pitch_table;
  ArmRadii arm_radii;
  std::vector<BodyCapsule> body;
};

class NaoModel {
 public:
  // Validates the spec (all 12 joints, min < max, positive lengths/velocities/radii, table
  // sorted by yaw) and derives the DH chains; throws NaoModelError naming `origin`.
  explicit NaoModel(NaoModelSpec spec, const std::string& origin = "NaoModel");

  const std::string& name() const { return spec_.name; }
  const NaoLengths& lengths() const { return spec_.lengths; }
  const ArmChain& chain(ArmSide side) const { return chains_[static_cast<int>(side)]; }
  const JointInfo& joint(const std::string& name) const;  // throws NaoModelError for an unknown name
  const JointInfo& arm_joint(ArmSide side, int index) const { return arm_joints_[static_cast<int>(side)][index]; }
  const JointInfo& head_yaw() const { return head_yaw_; }
  const JointInfo& head_pitch() const { return head_pitch_; }
  const std::vector<HeadPitchRow>& head_pitch_table() const { return spec_.head_pitch_table; }
  // HeadPitch range allowed at this HeadYaw (linear interpolation of the anti-collision table,
  // intersected with HeadPitch's own limits; yaw outside the table uses its end rows).
  std::pair<double, double> head_pitch_range(double head_yaw_rad) const;
  const ArmRadii& arm_radii() const { return spec_.arm_radii; }
  const std::vector<BodyCapsule>& body_capsules() const { return spec_.body; }
  const NaoModelSpec& spec() const { return spec_; }

  // The ElbowOffsetY sign and shoulder offset sign of a side: +1 left, −1 right.
  static double side_sign(ArmSide side) { return side == ArmSide::left ? 1.0 : -1.0; }
  static const std::array<std::string, kArmJointCount>& arm_joint_names(ArmSide side);
  static const std::vector<std::string>& joint_names();  // head, left arm, right arm

 private:
  NaoModelSpec spec_;
  std::array<ArmChain, 2> chains_;
  std::array<std::array<JointInfo, kArmJointCount>, 2> arm_joints_;
  JointInfo head_yaw_, head_pitch_;
};

// The built-in NAO H25 V5 model (V6 uses the same tables as far as the sources say; nao.md §6).
NaoModel nao_model_default();
NaoModelSpec nao_model_default_spec();

// Model files: see config/nao_v5.json. Lengths in mm, angles in rad.
NaoModel nao_model_from_json(const nlohmann::json& document, const std::string& origin);
NaoModel load_nao_model(const std::filesystem::path& file);
nlohmann::json nao_model_to_json(const NaoModelSpec& spec);

}  // namespace startle::kinematics
