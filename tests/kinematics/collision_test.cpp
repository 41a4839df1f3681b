#include "core/kinematics/self_collision.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/kinematics/arm_ik.hpp"
#include "core/kinematics/capsule.hpp"
#include "core/kinematics/synthetic_motion.hpp"

using namespace startle::kinematics;

TEST(Capsule, ClosestPointsMatchBruteForce) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 300; ++k) {
    Eigen::Vector3d p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng)), q0(u(rng), u(rng), u(rng)),
        q1(u(rng), u(rng), u(rng));
    if (k % 10 == 0) q1 = q0;                      // a point
    if (k % 10 == 1) q1 = q0 + 0.5 * (p1 - p0);    // parallel
    const SegmentClosest c = closest_points(p0, p1, q0, q1);
    double brute = 1e9;
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; j <= 400; ++j)
        brute = std::min(brute, ((p0 + (p1 - p0) * (i / 400.0)) - (q0 + (q1 - q0) * (j / 400.0))).norm());
    EXPECT_LE(c.distance, brute + 1e-12);
    EXPECT_GE(c.distance, brute - 0.01);  // the grid is 1/400 of a segment
    EXPECT_NEAR((c.on_first - c.on_second).norm(), c.distance, 1e-12);
  }
}

TEST(SelfCollision, KnownPoses) {
  const NaoModel m = nao_model_default();
  EXPECT_FALSE(in_self_collision(m, limit_clamped_zero_pose(m)));
  // Arms hanging at the sides (NAO's rest): free.
  ArmsPose rest;
  rest.left = {1.5, 0.15, -1.2, -0.5, 0};
  rest.right = {1.5, -0.15, 1.2, 0.5, 0};
  EXPECT_FALSE(in_self_collision(m, rest));
  // Left hand brought to the face: the elbow bent fully inward with the arm raised.
  ArmsPose face = rest;
  face.left = {-0.6, -0.3, 0.0, -1.54, 0};
  const Clearance c = min_clearance(m, face);
  EXPECT_LT(c.min_clearance_m, 0) << c.first << " vs " << c.second;
  const CollisionResolution r = resolve_self_collision(m, face, {});
  EXPECT_TRUE(r.adjusted);
  EXPECT_FALSE(in_self_collision(m, r.pose));
  EXPECT_TRUE(within_limits(m, ArmSide::left, r.pose.left));
  // Pushed out, not thrown far away.
  double moved = 0;
  for (int j = 0; j < kArmJointCount; ++j) moved += std::abs(r.pose.left[j] - face.left[j]);
  EXPECT_LT(moved, 1.5);
}

TEST(SelfCollision, RandomPosesAreAlwaysPushedFreeWithinLimits) {
  const NaoModel m = nao_model_default();
  std::mt19937_64 rng(9);
  int colliding = 0;
  for (int k = 0; k < 1500; ++k) {
    ArmsPose p{random_arm_angles(m, ArmSide::left, rng), random_arm_angles(m, ArmSide::right, rng)};
    if (!in_self_collision(m, p)) continue;
    ++colliding;
    const CollisionResolution r = resolve_self_collision(m, p, {});
    EXPECT_FALSE(in_self_collision(m, r.pose));
    EXPECT_TRUE(within_limits(m, ArmSide::left, r.pose.left) && within_limits(m, ArmSide::right, r.pose.right));
  }
  EXPECT_GT(colliding, 50);  // the sample must actually exercise the push-out
}
