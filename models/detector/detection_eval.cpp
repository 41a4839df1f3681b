#include "models/detector/detection_eval.hpp"

#include <algorithm>
#include <numeric>
#include <set>

#include "models/detector/nms.hpp"

namespace startle::detector {

double average_precision(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& detections,
                         double iou_threshold) {
  if (truth.empty()) return 0;
  std::vector<std::size_t> order(detections.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return detections[a].confidence > detections[b].confidence; });
  std::vector<bool> matched(truth.size(), false);
  std::vector<double> precision, recall;
  int tp = 0, fp = 0;
  for (std::size_t i : order) {
    const auto& d = detections[i];
    int best = -1;
    double best_iou = iou_threshold;
    for (std::size_t g = 0; g < truth.size(); ++g) {
      if (matched[g] || truth[g].image != d.image) continue;
      const double o = iou(truth[g].box, d.box);
      if (o >= best_iou) {
        best_iou = o;
        best = static_cast<int>(g);
      }
    }
    if (best >= 0) {
      matched[static_cast<std::size_t>(best)] = true;
      ++tp;
    } else {
      ++fp;
    }
    precision.push_back(static_cast<double>(tp) / (tp + fp));
    recall.push_back(static_cast<double>(tp) / truth.size());
  }
  // Precision envelope (non-increasing from the right), sampled at recall 0, 0.01, ..., 1.
  for (std::size_t k = precision.size(); k-- > 1;) precision[k - 1] = std::max(precision[k - 1], precision[k]);
  double sum = 0;
  for (int r = 0; r <= 100; ++r) {
    const double level = r / 100.0;
    const auto it = std::lower_bound(recall.begin(), recall.end(), level - 1e-12);
    if (it != recall.end()) sum += precision[static_cast<std::size_t>(it - recall.begin())];
  }
  return sum / 101.0;
}

DetectionMetrics evaluate_detections(const std::vector<LabelledBox>& truth, const std::vector<LabelledBox>& detections,
                                     const LabelsClass& labels_class, int image_count) {
  const auto scored = [&](const LabelledBox& b, const std::string& c) { return b.label == c && (!labels_class || labels_class(b.image, c)); };
  std::set<std::string> classes;
  for (const auto& t : truth)
    if (scored(t, t.label)) classes.insert(t.label);
  std::set<int> seen_images;
  for (const auto* boxes : {&truth, &detections})
    for (const auto& b : *boxes) seen_images.insert(b.image);
  DetectionMetrics m;
  m.classes = static_cast<int>(classes.size());
  if (classes.empty()) return m;
  for (const auto& c : classes) {
    std::vector<LabelledBox> t, d;
    for (const auto& b : truth)
      if (scored(b, c)) t.push_back(b);
    for (const auto& b : detections)
      if (scored(b, c)) d.push_back(b);
    ClassMetrics& r = m.per_class[c];
    r.n = static_cast<int>(t.size());
    if (image_count > 0) {
      for (int i = 0; i < image_count; ++i) r.images += !labels_class || labels_class(i, c);
    } else {
      for (int i : seen_images) r.images += !labels_class || labels_class(i, c);
    }
    double sum = 0;
    for (int k = 0; k < 10; ++k) {
      const double ap = average_precision(t, d, 0.5 + 0.05 * k);
      if (k == 0) r.ap50 = ap;
      sum += ap;
    }
    r.ap50_95 = sum / 10;
    m.map50 += r.ap50;
    m.map50_95 += r.ap50_95;
  }
  m.map50 /= classes.size();
  m.map50_95 /= classes.size();
  return m;
}

}  // namespace startle::detector
