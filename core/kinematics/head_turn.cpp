#include "core/kinematics/head_turn.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace startle::kinematics {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180;

double normalise_deg(double a) {
  double r = std::remainder(a, 360.0);  // [−180, 180]
  return r <= -180.0 ? r + 360.0 : r;
}

}  // namespace

HeadTurnPlan plan_head_turn(const NaoModel& model, double azimuth_deg, const HeadTurnParams& params) {
  if (!std::isfinite(azimuth_deg)) throw std::invalid_argument("plan_head_turn: azimuth is not finite");
  if (!(params.capture_offset_deg >= 0) || !(params.yaw_margin_deg >= 0) || !std::isfinite(params.pitch_deg))
    throw std::invalid_argument("plan_head_turn: capture offset and yaw margin must be >= 0");
  const JointInfo& yaw = model.head_yaw();
  const double lo = yaw.min_rad + params.yaw_margin_deg * kDegToRad;
  const double hi = yaw.max_rad - params.yaw_margin_deg * kDegToRad;
  const double offset = params.capture_offset_deg * kDegToRad;
  if (!(hi - lo > 2 * offset)) throw std::invalid_argument("plan_head_turn: HeadYaw range cannot hold the capture views");

  HeadTurnPlan plan;
  plan.azimuth_deg = normalise_deg(azimuth_deg);
  const double theta = plan.azimuth_deg * kDegToRad;
  // The head must reach θ−offset … θ+offset; turn the body only by what the head cannot cover.
  if (theta + offset > hi) plan.body_turn_rad = theta + offset - hi;
  else if (theta - offset < lo) plan.body_turn_rad = theta - offset - lo;
  plan.head_yaw_rad = theta - plan.body_turn_rad;
  const auto pitch_at = [&](double head_yaw) {
    const auto [pmin, pmax] = model.head_pitch_range(head_yaw);
    return std::clamp(params.pitch_deg * kDegToRad, pmin, pmax);
  };
  plan.head_pitch_rad = pitch_at(plan.head_yaw_rad);
  const std::array<double, 3> deltas{0.0, -offset, offset};
  for (int i = 0; i < 3; ++i) {
    plan.capture_head_yaws_rad[i] = plan.head_yaw_rad + deltas[i];
    plan.capture_azimuths_deg[i] = normalise_deg(plan.azimuth_deg + deltas[i] / kDegToRad);
    plan.capture_head_pitches_rad[i] = pitch_at(plan.capture_head_yaws_rad[i]);
  }
  plan.min_head_turn_s = std::abs(plan.head_yaw_rad) / yaw.max_velocity_rad_s;
  return plan;
}

}  // namespace startle::kinematics
