// The object detector the fear module uses after turning: one BGR image in, detections in
// original-image pixels out, each with its model class and the scene object it maps to.
#pragma once
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace startle::detector {

struct Detection {
  std::string label;   // model class name
  std::string object;  // mapped scene object: dog|window|human|door|television, "" if unmapped
  float confidence = 0;
  cv::Rect2f box;      // original-image pixels
  int class_id = -1;   // index into the model's class names
};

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

// The shipped offline default: <startle home>/models/detector/nanodet/nanodet.json.
std::filesystem::path default_detector_sidecar();

}  // namespace startle::detector
