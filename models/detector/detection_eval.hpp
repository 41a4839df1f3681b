// COCO-style detection metrics: per class, detections ranked by confidence over all images are
// matched greedily to the best-overlapping unmatched ground truth (IoU >= t); AP is the
// 101-point interpolated area under precision/recall; mAP50 at t = 0.5, mAP50-95 the mean over
// t = 0.50, 0.55, ..., 0.95. Classes without ground truth are left out (as COCO does).
#pragma once
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace startle::detector {

struct LabelledBox {
  int image = 0;
  std::string label;
  cv::Rect2f box;
  float confidence = 1;  // ignored for ground truth
};

// AP of one class at one IoU threshold.
double average_precision(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& detections,
                         double iou_threshold);

struct DetectionMetrics {
  double map50 = 0, map50_95 = 0;
  std::map<std::string, double> ap50;  // per class with ground truth
  int classes = 0;
};

DetectionMetrics evaluate_detections(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& detections);

}  // namespace startle::detector
