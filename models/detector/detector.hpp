// The object detector the fear module uses after turning: one BGR image in, detections in
// original-image pixels out, each with its model class and the scene object it maps to.
#pragma once
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/vision/detection.hpp"

namespace startle::detector {

// The core type (core/vision/detection.hpp): the pipeline and vision use it without models/.
using Detection = vision::Detection;

class Detector {
 public:
  virtual ~Detector();
  virtual std::vector<Detection> detect(const cv::Mat& bgr) const = 0;
};

// Bad model files, sidecars or network outputs.
class DetectorError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads the model a JSON sidecar describes (see detector_spec.hpp for the format).
std::unique_ptr<Detector> load_detector(const std::filesystem::path& sidecar_json);

// The shipped offline default: COCO NanoDet with startle's door/window head,
// <startle home>/models/detector/nanodet_doorwin/nanodet_doorwin.json.
std::filesystem::path default_detector_sidecar();

// The COCO NanoDet that `startle train detector` trains heads on by default:
// <startle home>/models/detector/nanodet/nanodet.json.
std::filesystem::path nanodet_backbone_sidecar();

}  // namespace startle::detector
