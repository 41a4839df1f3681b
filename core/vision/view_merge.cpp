#include "core/vision/view_merge.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "core/vision/angular_distance.hpp"

namespace startle::vision {

std::vector<LocatedDetection> merge_views(const std::vector<LocatedDetection>& detections, double tolerance_deg) {
  if (!(tolerance_deg >= 0)) throw std::invalid_argument("merge_views: tolerance must be >= 0 degrees");
  std::vector<std::size_t> order(detections.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return detections[a].detection.confidence > detections[b].detection.confidence;
  });
  auto key = [](const LocatedDetection& d) { return d.detection.object.empty() ? d.detection.label : d.detection.object; };
  std::vector<LocatedDetection> kept;
  for (std::size_t i : order) {
    const auto& d = detections[i];
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const LocatedDetection& k) {
      return k.view != d.view && key(k) == key(d) && angular_difference_deg(k.azimuth_deg, d.azimuth_deg) <= tolerance_deg;
    });
    if (!duplicate) kept.push_back(d);
  }
  return kept;
}

}  // namespace startle::vision
