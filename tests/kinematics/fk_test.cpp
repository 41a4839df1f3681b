#include "core/kinematics/arm_fk.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/kinematics/ik_evaluation.hpp"
#include "core/kinematics/synthetic_motion.hpp"
#include "tests/kinematics/test_util.hpp"

using namespace startle::kinematics;

TEST(ForwardKinematics, ReproducesTheZeroPoseFixturesOfNaoMd) {
  const NaoModel m = nao_model_default();
  for (ArmSide s : kArmSides) {
    const ArmPoints p = forward_kinematics(m, s, ArmAngles{});
    const Eigen::Vector3d got[] = {p.elbow, p.wrist, p.hand};
    for (int i = 0; i < 3; ++i) {
      const auto& f = kLeftArmZeroPoseFixtures[i];
      const Eigen::Vector3d want(f.x_mm, NaoModel::side_sign(s) * f.y_mm, f.z_mm);
      EXPECT_LE((got[i] * 1e3 - want).norm(), 0.01) << f.point << " side " << static_cast<int>(s);
    }
    EXPECT_NEAR(p.shoulder.y() * 1e3, NaoModel::side_sign(s) * 98.0, 1e-9);
  }
}

TEST(ForwardKinematics, DhChainAgreesWithTheUrdfChain) {
  const NaoModel m = nao_model_default();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> any(-3.5, 3.5);
  double worst = 0;
  for (int k = 0; k < 3000; ++k) {
    for (ArmSide s : kArmSides) {
      ArmAngles q = k % 2 ? random_arm_angles(m, s, rng) : ArmAngles{any(rng), any(rng), any(rng), any(rng), any(rng)};
      const ArmPoints a = forward_kinematics(m, s, q), b = test::urdf_fk(m, s, q);
      worst = std::max({worst, (a.elbow - b.elbow).norm(), (a.wrist - b.wrist).norm(), (a.hand - b.hand).norm()});
    }
  }
  EXPECT_LT(worst * 1e3, 1e-9);
}

TEST(ForwardKinematics, JointAxesMatchFiniteDifferences) {
  const NaoModel m = nao_model_default();
  std::mt19937_64 rng(3);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    for (ArmSide s : kArmSides) {
      const ArmAngles q = random_arm_angles(m, s, rng);
      const ArmFrames f = arm_frames(m, s, q);
      for (int j = 0; j < kArmJointCount; ++j) {
        ArmAngles qp = q, qm = q;
        qp[j] += h, qm[j] -= h;
        const Eigen::Vector3d fd = (forward_kinematics(m, s, qp).hand - forward_kinematics(m, s, qm).hand) / (2 * h);
        const Eigen::Vector3d an = f.axes[j].cross(f.points.hand - f.origins[j]);
        EXPECT_LT((fd - an).norm(), 1e-7) << "joint " << j;
      }
    }
  }
}

TEST(ForwardKinematics, SignConventionsOfNaoMd) {
  const NaoModel m = nao_model_default();
  // ShoulderPitch > 0 lowers the arm, < 0 raises it.
  EXPECT_LT(forward_kinematics(m, ArmSide::left, {0.5, 0, 0, -0.05, 0}).elbow.z(), 0.1);
  EXPECT_GT(forward_kinematics(m, ArmSide::right, {-0.5, 0, 0, 0.05, 0}).elbow.z(), 0.1);
  // LShoulderRoll > 0 and RShoulderRoll < 0 move the arms outward.
  EXPECT_GT(forward_kinematics(m, ArmSide::left, {0, 0.8, 0, -0.05, 0}).elbow.y(), 0.113);
  EXPECT_LT(forward_kinematics(m, ArmSide::right, {0, -0.8, 0, 0.05, 0}).elbow.y(), -0.113);
  // LElbowRoll < 0 and RElbowRoll > 0 bend the forearm inward.
  EXPECT_LT(forward_kinematics(m, ArmSide::left, {0, 0, 0, -1.2, 0}).wrist.y(), 0.113);
  EXPECT_GT(forward_kinematics(m, ArmSide::right, {0, 0, 0, 1.2, 0}).wrist.y(), -0.113);
}
