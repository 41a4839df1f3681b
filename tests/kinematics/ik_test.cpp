#include "core/kinematics/arm_ik.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/kinematics/arm_fk.hpp"
#include "core/kinematics/synthetic_motion.hpp"

using namespace startle::kinematics;

namespace {
constexpr double kDeg = std::numbers::pi / 180;

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}
}  // namespace

// Singular set (where the direction targets do not determine every joint): ElbowRoll = 0 (arm
// straight: ElbowYaw undefined) and ShoulderRoll ± atan(ElbowOffsetY/UpperArmLength) = ±90°
// (upper arm along ±y: ShoulderPitch undefined). Both lie outside NAO's limits (|ElbowRoll| ≥
// 2°, the roll bound is 84°), so every in-limit configuration is away from them; we still
// report the smallest |ElbowRoll| sampled.
TEST(ArmIk, RoundTripOverTenThousandInLimitConfigurations) {
  const NaoModel m = nao_model_default();
  std::mt19937_64 rng(11);
  const IkParams params;
  double max_dir = 0, max_joint = 0, min_elbow_roll = 10;
  for (int k = 0; k < 10000; ++k) {
    for (ArmSide s : kArmSides) {
      const ArmAngles q = random_arm_angles(m, s, rng);
      const ArmIkResult r = solve_arm_ik(m, s, arm_directions(m, s, q), params);
      ASSERT_TRUE(r.reachable);
      ASSERT_FALSE(r.used_fallback);
      max_dir = std::max(max_dir, r.max_error_rad());
      for (int j = 0; j < kWristYaw; ++j) max_joint = std::max(max_joint, std::abs(r.q[j] - q[j]));
      min_elbow_roll = std::min(min_elbow_roll, std::abs(q[kElbowRoll]));
      // An independent check of the achieved directions: recompute them by FK.
      const ArmPoints p = forward_kinematics(m, s, r.q), p0 = forward_kinematics(m, s, q);
      EXPECT_LT((p.wrist - p0.wrist).norm(), 1e-9);
    }
  }
  EXPECT_LE(max_dir / kDeg, 0.01);
  EXPECT_LE(max_joint, 1e-6);
  RecordProperty("max_dir_err_deg", std::to_string(max_dir / kDeg));
  RecordProperty("max_joint_err_rad", std::to_string(max_joint));
  EXPECT_GE(min_elbow_roll, m.joint("RElbowRoll").min_rad - 1e-12);
}

TEST(ArmIk, UnreachableTargetsStayInLimitsAndMatchBruteForce) {
  const NaoModel m = nao_model_default();
  std::mt19937_64 rng(5);
  const IkParams params;
  int unreachable = 0;
  for (int k = 0; k < 400 && unreachable < 8; ++k) {
    const ArmSide s = k % 2 ? ArmSide::left : ArmSide::right;
    const ArmTarget t{random_unit(rng), random_unit(rng)};
    const ArmIkResult r = solve_arm_ik(m, s, t, params);
    ASSERT_TRUE(within_limits(m, s, r.q));
    if (r.reachable) {
      EXPECT_LT(r.max_error_rad(), 1e-9);
      continue;
    }
    ++unreachable;
    EXPECT_TRUE(r.used_fallback);
    // Brute force: a 6° grid over the four direction joints (cost = summed squared chord).
    auto cost = [&](const ArmAngles& q) {
      const ArmTarget g = arm_directions(m, s, q);
      return (g.upper_dir - t.upper_dir).squaredNorm() + (g.fore_dir - t.fore_dir).squaredNorm();
    };
    double best = 1e9;
    const double step = 6 * kDeg;
    const JointInfo &j0 = m.arm_joint(s, 0), &j1 = m.arm_joint(s, 1), &j2 = m.arm_joint(s, 2), &j3 = m.arm_joint(s, 3);
    for (double a = j0.min_rad; a <= j0.max_rad; a += step)
      for (double b = j1.min_rad; b <= j1.max_rad; b += step)
        for (double c = j2.min_rad; c <= j2.max_rad; c += step)
          for (double d = j3.min_rad; d <= j3.max_rad; d += step) best = std::min(best, cost({a, b, c, d, 0}));
    // The solver may not be worse than the coarse grid (allowing for the grid being coarse only
    // in the solver's favour: a local minimum would show up as a clearly larger cost).
    EXPECT_LE(cost(r.q), best + 1e-9) << "target " << k;
  }
  EXPECT_GE(unreachable, 8);
}

TEST(ArmIk, ElbowYawStaysContinuousThroughAStraightArm) {
  const NaoModel m = nao_model_default();
  const IkParams params;
  // The elbow bends downward (ElbowYaw 90°), straightens, then bends inward (ElbowYaw 0°): at
  // the straight arm ElbowYaw is undefined and the exact solution jumps by 90°.
  ArmAngles prev{};
  double max_step = 0, exact_jump = 0, max_err = 0, prev_exact = 0;
  for (int k = 0; k <= 200; ++k) {
    const double t = -1 + 2.0 * k / 200;
    const ArmAngles source{0.3, 0.4, t < 0 ? std::numbers::pi / 2 : 0.0, -std::abs(t) * 20 * kDeg, 0};
    const ArmTarget target = arm_directions(m, ArmSide::left, source);
    const ArmIkResult r = solve_arm_ik(m, ArmSide::left, target, params, k ? &prev : nullptr);
    const ArmIkResult exact = solve_arm_ik(m, ArmSide::left, target, params);
    ASSERT_TRUE(within_limits(m, ArmSide::left, r.q));
    if (k) {
      max_step = std::max(max_step, std::abs(r.q[kElbowYaw] - prev[kElbowYaw]));
      exact_jump = std::max(exact_jump, std::abs(exact.q[kElbowYaw] - prev_exact));
    }
    max_err = std::max(max_err, r.max_error_rad());
    prev = r.q;
    prev_exact = exact.q[kElbowYaw];
  }
  EXPECT_GT(exact_jump, 1.0);  // without continuity the yaw would flip
  EXPECT_LT(max_step, 0.25) << "ElbowYaw jumped by " << max_step << " rad in one step";
  EXPECT_LT(max_err, params.elbow_singular_band_rad) << "blending may cost at most the band's angle";
}

TEST(ArmIk, BadTargetsThrow) {
  const NaoModel m = nao_model_default();
  EXPECT_THROW(solve_arm_ik(m, ArmSide::left, {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()}, {}), std::invalid_argument);
  EXPECT_THROW(solve_arm_ik(m, ArmSide::left, {Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::UnitX()}, {}),
               std::invalid_argument);
}
