#include "core/robot/robot.hpp"

#include <cmath>

namespace startle::robot {

void JointTrajectory::validate() const {
  if (joint_names.empty()) throw std::invalid_argument("trajectory has no joints");
  if (times_s.size() != angles.size()) throw std::invalid_argument("trajectory: times and frames differ in count");
  for (std::size_t k = 0; k < times_s.size(); ++k) {
    if (!std::isfinite(times_s[k]) || times_s[k] <= (k ? times_s[k - 1] : 0.0))
      throw std::invalid_argument("trajectory: times must be finite, positive and strictly increasing");
    if (angles[k].size() != joint_names.size()) throw std::invalid_argument("trajectory: frame size differs from joint count");
    for (double a : angles[k])
      if (!std::isfinite(a)) throw std::invalid_argument("trajectory: non-finite angle");
  }
}

}  // namespace startle::robot
