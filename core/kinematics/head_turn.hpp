// Head/body turn planning toward a sound azimuth: HeadYaw within its limits (with the
// yaw-dependent HeadPitch limits), a body turn when the head alone cannot cover the target and
// the ±capture offsets, and the head yaws of the three camera views (θ, θ−15°, θ+15°).
#pragma once

#include <array>

#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

struct HeadTurnParams {
  double capture_offset_deg = 15;  // the paper's side views
  double yaw_margin_deg = 1;       // kept from the HeadYaw limits
  double pitch_deg = 0;            // desired HeadPitch (positive looks down), clamped per yaw
};

struct HeadTurnPlan {
  double azimuth_deg = 0;     // the request normalised to (−180, 180], torso frame, + = left
  double body_turn_rad = 0;   // e.g. ALMotion.moveTo(0, 0, body_turn_rad); 0 when the head suffices
  double head_yaw_rad = 0;    // after the body turn: looks at the azimuth
  double head_pitch_rad = 0;
  // Views for θ, θ−offset, θ+offset (world azimuths), as head yaws after the body turn, and the
  // pitch allowed at each.
  std::array<double, 3> capture_azimuths_deg{};
  std::array<double, 3> capture_head_yaws_rad{};
  std::array<double, 3> capture_head_pitches_rad{};
  double min_head_turn_s = 0;  // |head_yaw| / HeadYaw max velocity, from a centred head
};

// Throws std::invalid_argument for a non-finite azimuth or inconsistent params.
HeadTurnPlan plan_head_turn(const NaoModel& model, double azimuth_deg, const HeadTurnParams& params = {});

}  // namespace startle::kinematics
