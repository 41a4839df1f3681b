// The Detector implementation on OpenCV DNN for every supported format: preprocess (letterbox or
// stretch + normalisation), forward, decode, class-wise NMS, optional cross-class suppression,
// boxes back to original pixels, class map to scene objects.
#pragma once
#include <memory>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <string>
#include <utility>
#include <vector>

#include "models/detector/detector.hpp"
#include "models/detector/detector_spec.hpp"

namespace startle::detector {

class OpenCvDetector : public Detector {
 public:
  // Loads the network and runs one forward pass on a grey image to check the output shapes.
  explicit OpenCvDetector(DetectorSpec spec);
  std::vector<Detection> detect(const cv::Mat& bgr) const override;
  const DetectorSpec& spec() const { return spec_; }

  // The raw outputs for a prepared 1x3xHxW blob, with their names (for tests and tools).
  std::vector<std::pair<std::string, cv::Mat>> forward_raw(const cv::Mat& blob) const;

 private:
  std::vector<cv::Mat> forward(const cv::Mat& blob) const;

  DetectorSpec spec_;
  mutable cv::dnn::Net net_;  // forward() mutates the net's buffers
  std::vector<std::string> output_names_;
  mutable std::mutex mutex_;
};

std::unique_ptr<OpenCvDetector> make_detector(const DetectorSpec& spec);

}  // namespace startle::detector
