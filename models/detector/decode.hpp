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

// One level of a GFL (NanoDet-style) head, appended to `out`: per cell `classes` probabilities at
// `scores` and 4 x `bins` side-distribution logits at `reg` (rows `scores_step` / `reg_step`
// floats apart); every class at or above `threshold` is a candidate of id class_offset + c.
void decode_gfl_level(const float* scores, std::size_t scores_step, const float* reg, std::size_t reg_step, int cells,
                      int classes, int class_offset, int bins, int stride, int grid_width, float threshold,
                      std::vector<Candidate>& out);

// "1x25200x85" for messages.
std::string shape_string(const cv::Mat& m);

}  // namespace startle::detector
