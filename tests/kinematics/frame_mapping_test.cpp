#include "core/kinematics/frame_mapping.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>

#include "core/kinematics/arm_retargeter.hpp"
#include "core/kinematics/synthetic_motion.hpp"

using namespace startle::kinematics;

namespace {

// A subject facing the camera in MediaPipe world coordinates: their left shoulder (landmark 11)
// appears on the image's right (+x), y points down, z away from the camera.
HumanArmFrame facing_camera() {
  HumanArmFrame f;
  f.l_shoulder = {0.18, -0.45, 0.0};
  f.r_shoulder = {-0.18, -0.45, 0.0};
  f.l_elbow = f.l_shoulder + Eigen::Vector3d(0, 0.28, 0);  // hanging down
  f.l_wrist = f.l_elbow + Eigen::Vector3d(0, 0.25, 0);
  f.r_elbow = f.r_shoulder + Eigen::Vector3d(0, 0.28, 0);
  f.r_wrist = f.r_elbow + Eigen::Vector3d(0, 0.25, 0);
  return f;
}

}  // namespace

TEST(FrameMapping, AxesOfTheSubjectBecomeNaoTorsoAxes) {
  const Eigen::Matrix3d R = mediapipe_to_torso_rotation();
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);  // a proper rotation, no mirroring
  EXPECT_TRUE((R * Eigen::Vector3d(0, 0, -1)).isApprox(Eigen::Vector3d::UnitX()));  // towards the camera = forward
  EXPECT_TRUE((R * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d::UnitY()));   // image right = subject's left
  EXPECT_TRUE((R * Eigen::Vector3d(0, -1, 0)).isApprox(Eigen::Vector3d::UnitZ()));  // image up = up
  const Eigen::Vector3d p(0.1, -0.2, 0.3);
  EXPECT_TRUE((R * torso_to_mediapipe(p)).isApprox(p));
}

TEST(FrameMapping, SubjectsLeftArmDrivesNaosLeftArm) {
  HumanArmFrame f = facing_camera();
  // The subject lifts their LEFT arm sideways (towards +x in the image) and reaches FORWARD
  // (towards the camera) with the right one.
  f.l_elbow = f.l_shoulder + Eigen::Vector3d(0.28, 0, 0);
  f.l_wrist = f.l_elbow + Eigen::Vector3d(0.25, 0, 0);
  f.r_elbow = f.r_shoulder + Eigen::Vector3d(0, 0, -0.28);
  f.r_wrist = f.r_elbow + Eigen::Vector3d(0.08, 0, -0.24);  // elbow slightly bent inward
  const HumanArmVectors h = human_link_vectors(f, Eigen::Matrix3d::Identity());
  EXPECT_TRUE(h.left.upper.normalized().isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(h.right.upper.normalized().isApprox(Eigen::Vector3d::UnitX()));

  // Through IK: NAO's left arm goes outward (LShoulderRoll at its outward limit side), the
  // right arm points forward (RShoulderPitch ≈ 0).
  const ArmRetargeter rt(nao_model_default());
  const FrameSolution sol = rt.solve_frame(f, rt.alignment_for({f}));
  EXPECT_GT(sol.pose.left[kShoulderRoll], 1.2);
  EXPECT_NEAR(sol.pose.right[kShoulderPitch], 0.0, 1e-6);
  EXPECT_TRUE(sol.ik_reachable[1]);
  EXPECT_FALSE(sol.ik_reachable[0]);  // straight sideways is beyond LShoulderRoll's 76°
  EXPECT_NEAR(sol.pose.left[kShoulderRoll], nao_model_default().joint("LShoulderRoll").max_rad, 1e-9);
  // Upper arms hanging, forearms forward-down: ShoulderPitch = +90° (positive lowers the arm).
  HumanArmFrame down = facing_camera();
  down.l_wrist = down.l_elbow + Eigen::Vector3d(0, 0.2, -0.15);
  down.r_wrist = down.r_elbow + Eigen::Vector3d(0, 0.2, -0.15);
  const FrameSolution d = rt.solve_frame(down, Eigen::Matrix3d::Identity());
  EXPECT_TRUE(d.reachable()) << d.ik_reachable[0] << d.ik_reachable[1] << d.collision_adjusted;
  EXPECT_NEAR(d.pose.left[kShoulderPitch], std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(d.pose.right[kShoulderPitch], std::numbers::pi / 2, 1e-9);
  // A straight human arm is out of reach: NAO's forearm at ElbowRoll's 2° limit is still
  // 2° + atan(15/105) = 10.1° off the shoulder→elbow line (the ElbowOffsetY), so the two
  // direction errors share that gap.
  const FrameSolution straight = rt.solve_frame(facing_camera(), Eigen::Matrix3d::Identity());
  EXPECT_FALSE(straight.reachable());
  EXPECT_FALSE(straight.collision_adjusted);
  EXPECT_LT(straight.max_error_rad(), 0.5 * (2 + 8.14) * std::numbers::pi / 180);
  EXPECT_GT(straight.max_error_rad(), 1 * std::numbers::pi / 180);
}

TEST(FrameMapping, Eq1KeepsDirectionAndTakesRobotLength) {
  const NaoModel m = nao_model_default();
  const ArmLinkVectors human{{0.1, 0.2, -0.25}, {0.3, -0.1, 0.05}};
  const ArmLinkVectors robot = retarget_eq1(m, human);
  EXPECT_NEAR(robot.upper.norm(), std::hypot(0.105, 0.015), 1e-15);
  EXPECT_NEAR(robot.fore.norm(), 0.05595, 1e-15);
  EXPECT_NEAR(robot.upper.normalized().dot(human.upper.normalized()), 1.0, 1e-15);
  EXPECT_NEAR(robot.fore.normalized().dot(human.fore.normalized()), 1.0, 1e-15);
}

TEST(FrameMapping, ShoulderAlignmentUndoesABodyTurn) {
  const Eigen::Vector3d lu(0.3, 0.2, -0.5), lf(0.5, 0, 0.2), ru(0.1, -0.4, -0.3), rf(0.2, 0.3, 0.4);
  const HumanArmFrame straight = human_frame_from_directions(lu, lf, ru, rf, 0.3, 0.25, 0.0);
  const HumanArmFrame turned = human_frame_from_directions(lu, lf, ru, rf, 0.3, 0.25, 0.4);
  const ArmRetargeter rt(nao_model_default());
  const HumanArmVectors a = human_link_vectors(straight, rt.alignment_for({straight}));
  const HumanArmVectors b = human_link_vectors(turned, rt.alignment_for({turned}));
  EXPECT_LT((a.left.upper - b.left.upper).norm(), 1e-12);
  EXPECT_LT((a.right.fore - b.right.fore).norm(), 1e-12);
}

TEST(FrameMapping, DegenerateLandmarksAreClearErrors) {
  HumanArmFrame f = facing_camera();
  f.l_elbow = f.l_shoulder;
  EXPECT_THROW(human_link_vectors(f, Eigen::Matrix3d::Identity()), RetargetInputError);
  f = facing_camera();
  f.r_wrist.x() = std::numeric_limits<double>::quiet_NaN();
  try {
    human_link_vectors(f, Eigen::Matrix3d::Identity());
    FAIL();
  } catch (const RetargetInputError& e) {
    EXPECT_NE(std::string(e.what()).find("right forearm"), std::string::npos) << e.what();
  }
}
