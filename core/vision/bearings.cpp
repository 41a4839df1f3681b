#include "core/vision/bearings.hpp"

#include "core/vision/capture_plan.hpp"

namespace startle::vision {

std::vector<LocatedDetection> locate_detections(const std::vector<Detection>& detections,
                                                const CameraModel& camera, double camera_azimuth_deg, int view) {
  std::vector<LocatedDetection> out;
  out.reserve(detections.size());
  for (const auto& d : detections) {
    LocatedDetection l;
    l.detection = d;
    l.view = view;
    l.index = static_cast<int>(out.size());
    l.camera_azimuth_deg = camera_azimuth_deg;
    l.azimuth_deg = wrap_degrees(camera_azimuth_deg + camera.bearing_deg(d.box.x + d.box.width / 2.0));
    l.elevation_deg = camera.elevation_deg(d.box.y + d.box.height / 2.0);
    out.push_back(std::move(l));
  }
  return out;
}

}  // namespace startle::vision
