#include "core/vision/capture_plan.hpp"

#include <cmath>
#include <stdexcept>

#include "core/util/angles.hpp"

namespace startle::vision {

double wrap_degrees(double a) {
  if (!std::isfinite(a)) throw std::invalid_argument("angle is not finite");
  return util::wrap_degrees(a);
}

CapturePlan make_capture_plan(double sound_azimuth_deg, double offset_deg, double max_head_yaw_deg) {
  if (!(offset_deg >= 0 && offset_deg <= 90)) throw std::invalid_argument("capture plan: offset must be in [0, 90] degrees");
  if (!(max_head_yaw_deg > offset_deg)) throw std::invalid_argument("capture plan: head yaw range must exceed the offset");
  CapturePlan plan;
  plan.sound_azimuth_deg = wrap_degrees(sound_azimuth_deg);
  const double theta = plan.sound_azimuth_deg;
  plan.view_azimuths_deg = {theta, wrap_degrees(theta - offset_deg), wrap_degrees(theta + offset_deg)};
  // Turn the body to face the sound only when the outer view is out of the head's reach.
  plan.body_yaw_deg = std::abs(theta) + offset_deg > max_head_yaw_deg ? theta : 0.0;
  for (double v : plan.view_azimuths_deg) plan.head_yaws_deg.push_back(wrap_degrees(v - plan.body_yaw_deg));
  return plan;
}

}  // namespace startle::vision
