#include "models/detector/nms.hpp"

#include <algorithm>
#include <numeric>

namespace startle::detector {

float iou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float x1 = std::max(a.x, b.x), y1 = std::max(a.y, b.y);
  const float x2 = std::min(a.x + a.width, b.x + b.width), y2 = std::min(a.y + a.height, b.y + b.height);
  const float inter = std::max(0.f, x2 - x1) * std::max(0.f, y2 - y1);
  const float uni = std::max(0.f, a.width) * std::max(0.f, a.height) + std::max(0.f, b.width) * std::max(0.f, b.height) - inter;
  return uni > 0 ? inter / uni : 0.f;
}

namespace {
std::vector<int> by_score(const std::vector<Candidate>& c) {
  std::vector<int> order(c.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return c[a].score > c[b].score; });
  return order;
}
}  // namespace

std::vector<int> classwise_nms(const std::vector<Candidate>& candidates, float iou_threshold, int max_keep) {
  std::vector<int> kept;
  for (int i : by_score(candidates)) {
    if (static_cast<int>(kept.size()) >= max_keep) break;
    bool suppressed = false;
    for (int k : kept) {
      if (candidates[k].class_id == candidates[i].class_id && iou(candidates[k].box, candidates[i].box) > iou_threshold) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) kept.push_back(i);
  }
  return kept;
}

std::vector<int> suppress_cross_class(const std::vector<Candidate>& candidates, const std::vector<int>& kept,
                                      float iou_threshold) {
  std::vector<int> out;
  for (int i : kept) {
    bool suppressed = false;
    for (int k : out) {
      if (candidates[k].class_id != candidates[i].class_id && iou(candidates[k].box, candidates[i].box) > iou_threshold) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) out.push_back(i);
  }
  return out;
}

std::vector<int> yield_to_base_classes(const std::vector<Candidate>& candidates, const std::vector<int>& kept, int base_classes,
                                       float iou_threshold) {
  std::vector<int> out;
  for (int i : kept) {
    bool covered = false;
    if (candidates[i].class_id >= base_classes)
      for (int k : kept)
        if (candidates[k].class_id < base_classes && candidates[k].score >= candidates[i].score &&
            iou(candidates[k].box, candidates[i].box) > iou_threshold) {
          covered = true;
          break;
        }
    if (!covered) out.push_back(i);
  }
  return out;
}

}  // namespace startle::detector
