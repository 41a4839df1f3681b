// The normalised angular distance of Eq. 2 (score = p(sound) x confidence x (1 - distance)):
//   distance = min(1, |wrap(object azimuth - sound azimuth)| / S)
// where S is the half-width of the azimuth range the capture plan sees: the largest offset of a
// view from the sound direction plus half the horizontal field of view (15 + 60.9/2 = 45.45 deg
// for NAO's plan). So an object straight at the sound is 0, one at the outer edge of the outer
// views is 1, and the distance grows linearly in between.
#pragma once
#include "core/vision/camera_model.hpp"
#include "core/vision/capture_plan.hpp"

namespace startle::vision {

// |wrap(a - b)| in [0, 180].
double angular_difference_deg(double a_deg, double b_deg);

// S above; at most 180.
double coverage_half_span_deg(const CapturePlan& plan, const CameraModel& camera);

// In [0, 1]; half_span_deg must be > 0.
double normalised_angular_distance(double object_azimuth_deg, double sound_azimuth_deg, double half_span_deg);

}  // namespace startle::vision
