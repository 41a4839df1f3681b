// COCO-style detection metrics: per class, detections ranked by confidence over all images are
// matched greedily to the best-overlapping unmatched ground truth (IoU >= t); AP is the
// 101-point interpolated area under precision/recall; mAP50 at t = 0.5, mAP50-95 the mean over
// t = 0.50, 0.55, ..., 0.95. Classes without ground truth are left out (as COCO does).
// Partly labelled data (a source that labels doors but not windows): a class is scored only on
// the images that label it, so a window found in a door-only photo is neither a hit nor a miss.
#pragma once
#include <functional>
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

struct ClassMetrics {
  double ap50 = 0, ap50_95 = 0;
  int n = 0;       // ground-truth boxes scored
  int images = 0;  // images the class was scored on (those that label it)
};

struct DetectionMetrics {
  double map50 = 0, map50_95 = 0;
  std::map<std::string, ClassMetrics> per_class;  // classes with ground truth
  int classes = 0;
};

// Whether `image` labels `label` (its boxes of that class are the whole truth); default: all do.
using LabelsClass = std::function<bool(int image, const std::string& label)>;

// `image_count`: images 0..image_count-1 were evaluated (for ClassMetrics::images; 0: counted
// from the boxes).
DetectionMetrics evaluate_detections(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& detections,
                                     const LabelsClass& labels_class = {}, int image_count = 0);

}  // namespace startle::detector
