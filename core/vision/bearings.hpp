// Where detected objects are around the robot: each detection's azimuth in the trial's robot
// frame = camera azimuth at capture (body yaw + head yaw) + the box centre's bearing.
#pragma once
#include <vector>

#include "core/vision/camera_model.hpp"
#include "core/vision/detection.hpp"

namespace startle::vision {

struct LocatedDetection {
  Detection detection;
  int view = 0;                // index into the capture plan's views
  int index = 0;               // position of the detection in its view's list
  double camera_azimuth_deg = 0;
  double azimuth_deg = 0;      // wrapped to (-180, 180]
  double elevation_deg = 0;    // of the box centre, relative to the optical axis
};

// `camera` must have the size of the image the detections came from.
std::vector<LocatedDetection> locate_detections(const std::vector<Detection>& detections,
                                                const CameraModel& camera, double camera_azimuth_deg, int view);

}  // namespace startle::vision
