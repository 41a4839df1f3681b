#include "core/vision/angular_distance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace startle::vision {

double angular_difference_deg(double a, double b) { return std::abs(wrap_degrees(a - b)); }

double coverage_half_span_deg(const CapturePlan& plan, const CameraModel& camera) {
  double widest = 0;
  for (double v : plan.view_azimuths_deg) widest = std::max(widest, angular_difference_deg(v, plan.sound_azimuth_deg));
  return std::min(180.0, widest + camera.hfov_deg / 2);
}

double normalised_angular_distance(double object_azimuth_deg, double sound_azimuth_deg, double half_span_deg) {
  if (!(half_span_deg > 0)) throw std::invalid_argument("normalised angular distance: span must be > 0 degrees");
  return std::min(1.0, angular_difference_deg(object_azimuth_deg, sound_azimuth_deg) / half_span_deg);
}

}  // namespace startle::vision
