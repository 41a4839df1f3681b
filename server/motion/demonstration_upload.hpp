// Turns a demonstration uploaded by the Record page (MediaPipe Pose world landmarks 11–16 per
// frame, with visibility) into a motion clip, rejecting malformed or implausible uploads with 4xx.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/config/config_loader.hpp"
#include "models/motion/motion_clip.hpp"

namespace startle::server {

struct UploadLimits {
  double min_fps = 2, max_fps = 120;
  std::size_t max_frames = 7200;
  double min_duration_s = 1.5, max_duration_s = 60;
  double max_coordinate_m = 2.5;
  double min_visibility = 0.5;
  std::vector<std::string> fear_classes;  // motion.classes
};
UploadLimits upload_limits(const config::Config& cfg);

// Body: {"fear_class", "subject", "fps", "frames": [null | [[x,y,z,visibility] × 6 for ids
// 11,12,13,14,15,16]], optional "trim": {"start","end"} (frame indices, end exclusive),
// "source", "landmark_ids", "min_visibility" (default recorder.min_visibility: joints seen with
// less are masked and interpolated over time)}. Throws HttpError 400 (shape/type) or 422 (values out of range,
// no person, implausible body). The clip's id is left empty.
motion::MotionClip parse_demonstration(const nlohmann::json& body, const UploadLimits& limits);

// Median shoulder width and median upper-arm/forearm lengths (left, right) of a clip, metres.
struct BodyMeasures {
  double shoulder_width = 0, l_upper = 0, l_fore = 0, r_upper = 0, r_fore = 0;
};
BodyMeasures measure_body(const motion::MotionClip& clip);

}  // namespace startle::server
