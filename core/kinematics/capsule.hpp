// Closest points between two line segments, the primitive of the capsule collision checks.
#pragma once

#include <Eigen/Core>

namespace startle::kinematics {

struct SegmentClosest {
  Eigen::Vector3d on_first, on_second;
  double distance = 0;
};

// Segments p0→p1 and q0→q1 (either may be a point).
SegmentClosest closest_points(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1);

}  // namespace startle::kinematics
