#include "core/video/nao_body.hpp"

#include <Eigen/Geometry>

#include "core/video/arm_view.hpp"

namespace startle::video {
namespace kin = startle::kinematics;
using Eigen::Vector3d;

namespace {

// NAO's plastic shell, its grey joints, the dark eye rings (BGR).
const cv::Vec3f kShell{0.93f, 0.93f, 0.92f};
const cv::Vec3f kJoint{0.42f, 0.43f, 0.45f};
const cv::Vec3f kEye{0.30f, 0.22f, 0.14f};

double angle_or(const std::map<std::string, double>& angles, const std::string& name, double fallback) {
  const auto it = angles.find(name);
  return it == angles.end() ? fallback : it->second;
}

Capsule capsule(const Vector3d& a, const Vector3d& b, double radius, const cv::Vec3f& colour, float specular = 0.35f) {
  return {a, b, radius, colour, specular};
}

}  // namespace

kin::ArmAngles nao_rest_arm(kin::ArmSide side) {
  const double s = kin::NaoModel::side_sign(side);
  return {1.45, 0.15 * s, -1.2 * s, -0.5 * s, 0.0};
}

NaoBody pose_nao_body(const kin::NaoModel& model, const std::map<std::string, double>& angles) {
  NaoBody body;
  const Eigen::Matrix3d world = Eigen::AngleAxisd(angle_or(angles, "BodyYaw", 0.0), Vector3d::UnitZ()).toRotationMatrix();
  auto add = [&](const Vector3d& a, const Vector3d& b, double r, const cv::Vec3f& colour, float specular = 0.35f) {
    body.capsules.push_back(capsule(world * a, world * b, r, colour, specular));
  };

  // Head: the model's capsules; the head turns about the neck joint (yaw, then pitch: looking down
  // is positive pitch).
  const Vector3d neck(0, 0, model.lengths().neck_offset_z);
  const Eigen::Matrix3d head = (Eigen::AngleAxisd(angle_or(angles, "HeadYaw", 0.0), Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(angle_or(angles, "HeadPitch", 0.0), Vector3d::UnitY()))
                                   .toRotationMatrix();
  auto head_point = [&](const Vector3d& p) -> Vector3d { return neck + head * (p - neck); };
  double head_radius = 0.065;
  for (const auto& c : model.body_capsules()) {
    if (c.name == "head") {
      add(head_point(c.a), head_point(c.b), c.radius, kShell);
      body.head_centre = world * head_point(0.5 * (c.a + c.b));
      head_radius = c.radius;
    } else {
      add(c.a, c.b, c.radius, c.name == "neck" ? kJoint : kShell);
    }
  }
  const Vector3d centre = world.transpose() * body.head_centre;  // torso frame
  body.gaze = world * head * Vector3d::UnitX();
  for (double side : {1.0, -1.0}) {
    // Eyes on the face, ears on the sides: what makes the head's turn visible.
    const Vector3d eye = centre + head * Vector3d(0.86 * head_radius, side * 0.38 * head_radius, -0.05 * head_radius);
    add(eye, eye, 0.2 * head_radius, kEye, 0.6f);
    const Vector3d ear = centre + head * Vector3d(-0.05 * head_radius, side * 0.93 * head_radius, 0);
    add(ear, ear, 0.34 * head_radius, kJoint);
  }

  // Arms: forward kinematics of the measured (else resting) joint angles.
  const auto radii = model.arm_radii();
  for (auto side : kin::kArmSides) {
    const auto q = arm_angles_from(side, angles, nao_rest_arm(side));
    const auto p = kin::forward_kinematics(model, side, q);
    auto& out = body.arms[static_cast<std::size_t>(side)];
    out = {world * p.shoulder, world * p.elbow, world * p.wrist, world * p.hand};
    add(p.shoulder, p.shoulder, 1.25 * radii.upper_arm, kJoint);
    add(p.shoulder, p.elbow, radii.upper_arm, kShell);
    add(p.elbow, p.elbow, 1.1 * radii.forearm, kJoint);
    add(p.elbow, p.wrist, radii.forearm, kShell);
    add(p.wrist, p.hand, 0.85 * radii.hand, kJoint);
  }

  // Standing legs (hip offsets 50 mm sideways, 85 mm down; thigh 100 mm, tibia 102.9 mm).
  add(Vector3d(0, 0.05, -0.085), Vector3d(0, -0.05, -0.085), 0.042, kJoint);
  for (double side : {1.0, -1.0}) {
    const Vector3d hip(0, side * 0.05, -0.085), knee(0.005, side * 0.05, -0.185), ankle(0, side * 0.05, -0.288);
    add(hip, knee, 0.036, kShell);
    add(knee, knee, 0.033, kJoint);
    add(knee, ankle, 0.031, kShell);
    add(Vector3d(-0.02, side * 0.05, kNaoFloorZ + 0.022), Vector3d(0.075, side * 0.05, kNaoFloorZ + 0.022), 0.022, kShell);
  }
  return body;
}

}  // namespace startle::video
