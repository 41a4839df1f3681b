// Angles in degrees on the circle: the one wrap used by audio (DOA errors), vision (bearings,
// view merging), the simulated camera and the pipeline, so they all agree at ±180°.
#pragma once
#include <cmath>

namespace startle::util {

// To (-180, 180]. A non-finite angle stays non-finite (callers that must reject it check).
inline double wrap_degrees(double a) {
  double w = std::fmod(a, 360.0);
  if (w <= -180.0) w += 360.0;
  if (w > 180.0) w -= 360.0;
  return w;
}

// |wrap(a - b)| in [0, 180].
inline double angular_difference_deg(double a, double b) { return std::abs(wrap_degrees(a - b)); }

}  // namespace startle::util
