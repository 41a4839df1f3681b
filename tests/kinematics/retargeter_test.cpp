#include "core/kinematics/arm_retargeter.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "core/kinematics/ik_evaluation.hpp"
#include "core/kinematics/synthetic_motion.hpp"

using namespace startle::kinematics;

namespace {

void expect_playable(const NaoModel& m, const TimedTrajectory& tr, double period) {
  ASSERT_EQ(tr.joint_names, ArmRetargeter::joint_names());
  tr.validate();
  const std::vector<double> vmax = max_velocities(m, tr.joint_names);
  for (std::size_t k = 1; k < tr.frame_count(); ++k) {
    const double dt = tr.times_s[k] - tr.times_s[k - 1];
    EXPECT_LE(dt, period * tr.slowdown + 1e-9);
    for (std::size_t j = 0; j < vmax.size(); ++j)
      ASSERT_LE(std::abs(tr.angles[k][j] - tr.angles[k - 1][j]) / dt, vmax[j] * (1 + 1e-12))
          << tr.joint_names[j] << " at frame " << k;
  }
  for (const auto& row : tr.angles) {
    ArmsPose p;
    for (int j = 0; j < kArmJointCount; ++j) p.left[j] = row[j], p.right[j] = row[kArmJointCount + j];
    ASSERT_TRUE(within_limits(m, ArmSide::left, p.left) && within_limits(m, ArmSide::right, p.right));
    ASSERT_FALSE(in_self_collision(m, p));
  }
}

}  // namespace

TEST(ArmRetargeter, FiveSecondMotionNeverExceedsAMaxVelocity) {
  const NaoModel m = nao_model_default();
  const ArmRetargeter rt(m);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto frames = synthetic_startle_motion(5.0, 30.0, seed);
    RetargetReport report;
    const TimedTrajectory tr = rt.retarget(frames, 30.0, 0.02, report);
    EXPECT_EQ(report.frames, frames.size());
    EXPECT_GE(tr.duration_s(), 5.0 - 1e-9);
    EXPECT_NEAR(tr.duration_s(), 5.0 * tr.slowdown, 0.02 * tr.slowdown + 1e-9);
    EXPECT_DOUBLE_EQ(report.slowdown, tr.slowdown);
    expect_playable(m, tr, 0.02);
  }
}

TEST(ArmRetargeter, TooFastMotionIsSlowedAndReported) {
  const NaoModel m = nao_model_default();
  const ArmRetargeter rt(m);
  // The same motion claimed to run at 10× its frame rate: the raise takes 35 ms.
  const auto frames = synthetic_startle_motion(5.0, 30.0, 4);
  RetargetReport report;
  const TimedTrajectory tr = rt.retarget(frames, 300.0, 0.02, report);
  EXPECT_GT(tr.slowdown, 1.5);
  EXPECT_GT(tr.duration_s(), 0.5 * 1.5);
  expect_playable(m, tr, 0.02);
  // Slowed just enough: the fastest joint ends up near the target fraction of its limit.
  const double ratio = velocity_ratio(tr, max_velocities(m, tr.joint_names));
  EXPECT_GT(ratio, 0.8 * rt.params().velocity_fraction);
  EXPECT_LE(ratio, 1.0);
  // Shape kept: the end pose is the same as when the motion is played at its own pace.
  const TimedTrajectory paced = rt.retarget(frames, 30.0, 0.02);
  for (std::size_t j = 0; j < tr.joint_names.size(); ++j) EXPECT_NEAR(tr.angles.back()[j], paced.angles.back()[j], 1e-9);
}

TEST(ArmRetargeter, RandomHumanPosesRespectLimitsAndCollisions) {
  const NaoModel m = nao_model_default();
  const IkEvaluation ev = evaluate_ik(m, RetargetParams{}, 3000, 17);
  EXPECT_LE(ev.fk_fixture_max_err_mm, 0.01);
  EXPECT_LE(ev.roundtrip_max_dir_err_deg, 0.01);
  EXPECT_LE(ev.roundtrip_max_joint_err_rad, 1e-6);
  EXPECT_EQ(ev.limit_violations, 0u);
  EXPECT_EQ(ev.self_collisions, 0u);
  EXPECT_GT(ev.reachable, 500u);
  EXPECT_GT(ev.unreachable, 500u);
  EXPECT_LE(ev.reachable_max_dir_err_deg, 1.0);
  EXPECT_GT(ev.unreachable_max_dir_err_deg, 1.0);  // impossible poses are reported, not hidden
}

TEST(ArmRetargeter, BadInputIsAClearError) {
  const ArmRetargeter rt(nao_model_default());
  auto frames = synthetic_startle_motion(1.0, 30.0, 1);
  EXPECT_THROW(rt.retarget({}, 30.0, 0.02), std::invalid_argument);
  EXPECT_THROW(rt.retarget(frames, 0.0, 0.02), std::invalid_argument);
  EXPECT_THROW(rt.retarget(frames, 30.0, -1), std::invalid_argument);
  frames[7].l_wrist = frames[7].l_elbow;
  try {
    rt.retarget(frames, 30.0, 0.02);
    FAIL();
  } catch (const RetargetInputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 7"), std::string::npos) << e.what();
  }
  RetargetParams bad;
  bad.smoothing_window = 4;
  EXPECT_THROW(ArmRetargeter(nao_model_default(), bad), std::invalid_argument);
}
