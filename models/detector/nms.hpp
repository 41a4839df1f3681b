// Box overlap and non-maximum suppression: class-wise NMS (OpenCV 4.6 has no batched NMS) and
// the optional cross-class pass that drops one object scored as two classes on the same box.
#pragma once
#include <opencv2/core.hpp>
#include <vector>

namespace startle::detector {

struct Candidate {
  cv::Rect2f box;
  float score = 0;
  int class_id = 0;
};

// Intersection over union; 0 for empty boxes.
float iou(const cv::Rect2f& a, const cv::Rect2f& b);

// Greedy NMS within each class: highest score first (ties: lower index first); a box is dropped
// when it overlaps an already kept box of its class by IoU > iou_threshold. Returns indices into
// `candidates`, by descending score, at most max_keep of them.
std::vector<int> classwise_nms(const std::vector<Candidate>& candidates, float iou_threshold, int max_keep = 1 << 30);

// Among `kept` (descending score), drops a box that overlaps a higher-scored kept box of a
// different class by IoU > iou_threshold.
std::vector<int> suppress_cross_class(const std::vector<Candidate>& candidates, const std::vector<int>& kept,
                                      float iou_threshold);

// Among `kept`, drops a box of an added class (id >= base_classes: a trained door/window head)
// that overlaps a kept, at least as confident box of a base class (COCO's) by IoU > iou_threshold:
// the head learnt from photos with few people or animals in them and fires on some, and an object
// the base model sees there explains the place better than a door or window behind it.
std::vector<int> yield_to_base_classes(const std::vector<Candidate>& candidates, const std::vector<int>& kept, int base_classes,
                                       float iou_threshold);

}  // namespace startle::detector
