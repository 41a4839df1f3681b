#include "core/kinematics/head_turn.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace startle::kinematics;

namespace {
constexpr double kDeg = std::numbers::pi / 180;

void expect_within_limits(const NaoModel& m, const HeadTurnPlan& p) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(m.head_yaw().contains(p.capture_head_yaws_rad[i])) << p.capture_head_yaws_rad[i];
    const auto [lo, hi] = m.head_pitch_range(p.capture_head_yaws_rad[i]);
    EXPECT_GE(p.capture_head_pitches_rad[i], lo - 1e-12);
    EXPECT_LE(p.capture_head_pitches_rad[i], hi + 1e-12);
    // The view looks at the requested world azimuth: body turn + head yaw.
    EXPECT_NEAR(std::remainder(p.body_turn_rad + p.capture_head_yaws_rad[i] - p.capture_azimuths_deg[i] * kDeg,
                               2 * std::numbers::pi),
                0, 1e-12);
  }
}
}  // namespace

TEST(HeadTurn, HeadAloneWithinRange) {
  const NaoModel m = nao_model_default();
  const HeadTurnPlan p = plan_head_turn(m, 30);
  EXPECT_DOUBLE_EQ(p.body_turn_rad, 0);
  EXPECT_NEAR(p.head_yaw_rad, 30 * kDeg, 1e-12);
  EXPECT_NEAR(p.capture_head_yaws_rad[1], 15 * kDeg, 1e-12);
  EXPECT_NEAR(p.capture_head_yaws_rad[2], 45 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(p.capture_azimuths_deg[1], 15);
  EXPECT_NEAR(p.min_head_turn_s, 30 * kDeg / 8.26797, 1e-12);
  expect_within_limits(m, p);
  EXPECT_NEAR(plan_head_turn(m, -60).head_yaw_rad, -60 * kDeg, 1e-12);
}

TEST(HeadTurn, BodyTurnsWhenTheHeadCannotCoverTheViews) {
  const NaoModel m = nao_model_default();
  for (double az : {110.0, 119.0, 150.0, 180.0, -105.0, -179.0, 540.0 - 360.0 * 3}) {
    const HeadTurnPlan p = plan_head_turn(m, az);
    EXPECT_NE(p.body_turn_rad, 0) << az;
    expect_within_limits(m, p);
    // Minimal body turn: the outer view sits on the margin-reduced yaw limit.
    const double outer = std::max(std::abs(p.capture_head_yaws_rad[1]), std::abs(p.capture_head_yaws_rad[2]));
    EXPECT_NEAR(outer, m.head_yaw().max_rad - 1 * kDeg, 1e-9) << az;
  }
  const HeadTurnPlan wrap = plan_head_turn(m, 200);  // = −160°
  EXPECT_DOUBLE_EQ(wrap.azimuth_deg, -160);
  EXPECT_LT(wrap.body_turn_rad, 0);
}

TEST(HeadTurn, PitchFollowsTheYawDependentTable) {
  const NaoModel m = nao_model_default();
  HeadTurnParams look_up;
  look_up.pitch_deg = -38;  // as far up as allowed at yaw 0
  const HeadTurnPlan centre = plan_head_turn(m, 0, look_up);
  EXPECT_NEAR(centre.head_pitch_rad, -38 * kDeg, 1e-12);
  const HeadTurnPlan side = plan_head_turn(m, 87.49, look_up);
  EXPECT_NEAR(side.head_pitch_rad, -0.330041, 1e-6);  // clamped by the 87.49° row
  expect_within_limits(m, side);
  EXPECT_THROW(plan_head_turn(m, NAN), std::invalid_argument);
  HeadTurnParams silly;
  silly.capture_offset_deg = 130;
  EXPECT_THROW(plan_head_turn(m, 0, silly), std::invalid_argument);
}
