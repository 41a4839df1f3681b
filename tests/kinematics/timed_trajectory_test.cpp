#include "core/kinematics/timed_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace startle::kinematics;

namespace {

TimedTrajectory ramp(std::size_t n, double dt, double slope) {
  TimedTrajectory t;
  t.joint_names = {"A", "B"};
  for (std::size_t k = 0; k < n; ++k) {
    t.times_s.push_back(static_cast<double>(k) * dt);
    t.angles.push_back({slope * static_cast<double>(k) * dt, std::sin(static_cast<double>(k) * dt)});
  }
  return t;
}

}  // namespace

TEST(TimedTrajectory, ResampleIsExactOnLinearMotionAndKeepsTheEnd) {
  const TimedTrajectory t = ramp(31, 1.0 / 30, 2.0);  // 1 s at 30 fps
  const TimedTrajectory r = resample(t, 0.02);
  ASSERT_EQ(r.frame_count(), 51u);
  for (std::size_t k = 0; k < r.frame_count(); ++k) {
    EXPECT_NEAR(r.times_s[k], 0.02 * static_cast<double>(k), 1e-12);
    EXPECT_NEAR(r.angles[k][0], 2.0 * r.times_s[k], 1e-12);
  }
  EXPECT_DOUBLE_EQ(r.angles.back()[1], t.angles.back()[1]);
  // A duration that is not a multiple of the period ends on the source's last frame.
  const TimedTrajectory odd = resample(ramp(10, 0.033, 1.0), 0.02);
  EXPECT_DOUBLE_EQ(odd.times_s.back(), 9 * 0.033);
  EXPECT_LE(odd.times_s.back() - odd.times_s[odd.frame_count() - 2], 0.02 + 1e-12);
}

TEST(TimedTrajectory, SmoothingIsAZeroPhaseMovingAverage) {
  TimedTrajectory t = ramp(11, 0.1, 1.0);
  t.angles[5][1] = 10;  // a spike
  const TimedTrajectory s = smooth(t, 3);
  EXPECT_DOUBLE_EQ(s.angles.front()[1], t.angles.front()[1]);
  EXPECT_DOUBLE_EQ(s.angles.back()[1], t.angles.back()[1]);
  EXPECT_NEAR(s.angles[5][1], (t.angles[4][1] + 10 + t.angles[6][1]) / 3, 1e-12);
  for (std::size_t k = 0; k < t.frame_count(); ++k) EXPECT_NEAR(s.angles[k][0], t.angles[k][0], 1e-12);  // linear kept
  EXPECT_THROW(smooth(t, 2), std::invalid_argument);
}

TEST(TimedTrajectory, VelocityRatioAndTimeScaling) {
  const TimedTrajectory t = ramp(11, 0.1, 3.0);
  EXPECT_NEAR(velocity_ratio(t, {1.5, 100.0}), 2.0, 1e-12);
  const TimedTrajectory slow = scale_time(t, 2.0);
  EXPECT_NEAR(velocity_ratio(slow, {1.5, 100.0}), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(slow.slowdown, 2.0);
  EXPECT_NEAR(slow.duration_s(), 2.0, 1e-12);
  EXPECT_THROW(scale_time(t, 0.5), std::invalid_argument);
  EXPECT_NEAR(minimum_lead_in_s(t, {1.0, 0.0}, {2.0, 1.0}), 0.5, 1e-12);
}

TEST(TimedTrajectory, AngleInterpolationExport) {
  const TimedTrajectory t = resample(ramp(31, 1.0 / 30, 1.0), 0.02);
  const AngleInterpolationCall c = t.to_angle_interpolation();
  ASSERT_EQ(c.names, t.joint_names);
  ASSERT_EQ(c.angle_lists.size(), 2u);
  ASSERT_EQ(c.time_lists[1].size(), t.frame_count());
  EXPECT_NEAR(c.time_lists[0][0], 0.02, 1e-12);  // ALMotion needs times > 0
  for (std::size_t k = 1; k < c.time_lists[0].size(); ++k) EXPECT_GT(c.time_lists[0][k], c.time_lists[0][k - 1]);
  EXPECT_DOUBLE_EQ(c.angle_lists[1][7], t.angles[7][1]);
  EXPECT_NEAR(t.to_angle_interpolation(0.5).time_lists[0][0], 0.5, 1e-12);
}

TEST(TimedTrajectory, InvalidTrajectoriesAreRejected) {
  TimedTrajectory t = ramp(5, 0.1, 1.0);
  t.times_s[3] = t.times_s[2];
  EXPECT_THROW(t.validate(), std::invalid_argument);
  t = ramp(5, 0.1, 1.0);
  t.angles[2].pop_back();
  EXPECT_THROW(resample(t, 0.02), std::invalid_argument);
  t = ramp(5, 0.1, 1.0);
  t.angles[1][0] = NAN;
  EXPECT_THROW(t.to_angle_interpolation(), std::invalid_argument);
  EXPECT_THROW(resample(ramp(5, 0.1, 1.0), 0.0), std::invalid_argument);
  EXPECT_THROW(resample(ramp(5, 1e6, 1.0), 1e-6), std::invalid_argument);  // absurd frame count
}

TEST(TimedTrajectory, OnlyTheTooFastIntervalIsStretched) {
  // 2 s at 0.5 rad/s on joint A, except one 0.1 s interval where A jumps 1 rad (10 rad/s).
  TimedTrajectory t = ramp(21, 0.1, 0.5);
  for (std::size_t k = 11; k < t.frame_count(); ++k) t.angles[k][0] += 1.0;
  const std::vector<double> vmax = {4.0, 100.0};
  const TimedTrajectory s = stretch_fast_intervals(t, vmax, 0.5);
  ASSERT_EQ(s.frame_count(), t.frame_count());
  EXPECT_EQ(s.angles, t.angles);  // the path is untouched
  // Expected by hand: interval 10→11 moves 1.05 rad at ≤ 0.5 × 4 rad/s → 0.525 s; the other
  // 19 intervals (0.05 rad each, 0.5 rad/s ≤ 2 rad/s) keep 0.1 s.
  EXPECT_NEAR(s.times_s[11] - s.times_s[10], 1.05 / 2.0, 1e-12);
  for (std::size_t k = 1; k < s.frame_count(); ++k) {
    if (k == 11) continue;
    EXPECT_NEAR(s.times_s[k] - s.times_s[k - 1], 0.1, 1e-12) << k;
  }
  EXPECT_NEAR(s.duration_s(), 1.9 + 0.525, 1e-12);
  EXPECT_NEAR(s.slowdown, (1.9 + 0.525) / 2.0, 1e-12);
  EXPECT_NEAR(velocity_ratio(s, vmax), 0.5, 1e-12);
  // Uniform scaling would have needed 10 / (0.5 × 4) = 5× the whole motion.
  EXPECT_NEAR(velocity_ratio(t, vmax) / 0.5, 1.05 / 0.1 / 4.0 / 0.5, 1e-12);
  EXPECT_THROW(stretch_fast_intervals(t, {1.0}, 0.5), std::invalid_argument);
  EXPECT_THROW(stretch_fast_intervals(t, vmax, 0.0), std::invalid_argument);
}
