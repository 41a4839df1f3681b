// One detected object in one image: the type every detector returns (models/detector implements
// it for the shipped networks) and the pipeline, bearings and view merging consume.
#pragma once
#include <opencv2/core.hpp>
#include <string>

namespace startle::vision {

struct Detection {
  std::string label;   // model class name
  std::string object;  // mapped scene object: dog|window|human|door|television, "" if unmapped
  float confidence = 0;
  cv::Rect2f box;      // original-image pixels
  int class_id = -1;   // index into the model's class names
};

}  // namespace startle::vision
