// Cross-view de-duplication: the three views overlap, so one object is often seen twice. Two
// detections from different views with the same scene object (or, if unmapped, the same model
// class) whose azimuths differ by at most the tolerance are one object; the more confident stays.
#pragma once
#include <vector>

#include "core/vision/bearings.hpp"

namespace startle::vision {

// Returns the survivors by descending confidence.
std::vector<LocatedDetection> merge_views(const std::vector<LocatedDetection>& detections, double tolerance_deg = 10.0);

}  // namespace startle::vision
