// Raw network outputs -> scored candidate boxes in network-input pixels, one decoder per output
// format (YOLOv5, YOLOv8, Darknet region, FastestDet, NanoDet). Each checks the output shapes
// against the format and the class count and throws DetectorError when they do not fit.
#pragma once
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "models/detector/detector_spec.hpp"
#include "models/detector/nms.hpp"

namespace startle::detector {

// Candidates with score >= threshold (best class per location).
std::vector<Candidate> decode_outputs(const DetectorSpec& spec, const std::vector<cv::Mat>& outputs, float threshold);

// "1x25200x85" for messages.
std::string shape_string(const cv::Mat& m);

}  // namespace startle::detector
