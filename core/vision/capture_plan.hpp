// The three pictures taken after turning to a sound: views centred on the sound direction
// theta, theta - 15 deg and theta + 15 deg, as azimuths in the trial's robot frame and as head
// yaws relative to the body (the body turns when the head alone cannot reach a view).
#pragma once
#include <vector>

namespace startle::vision {

struct CapturePlan {
  double sound_azimuth_deg = 0;
  double body_yaw_deg = 0;                 // body turn before capturing (0 if the head reaches all views)
  std::vector<double> view_azimuths_deg;   // optical-axis azimuth of each view: theta, theta-offset, theta+offset
  std::vector<double> head_yaws_deg;       // head yaw for each view = view azimuth - body yaw
};

// NAO's HeadYaw range is +-119.5 deg (nao.md). Azimuths are wrapped to (-180, 180].
CapturePlan make_capture_plan(double sound_azimuth_deg, double offset_deg = 15.0, double max_head_yaw_deg = 119.5);

// Wraps an angle in degrees to (-180, 180].
double wrap_degrees(double angle_deg);

}  // namespace startle::vision
