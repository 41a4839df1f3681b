#include "models/detector/head/target_assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace startle::detector::head {

std::vector<LevelGrid> level_grids(cv::Size input, const std::vector<int>& strides) {
  std::vector<LevelGrid> out;
  for (int s : strides) out.push_back({s, (input.width + s - 1) / s, (input.height + s - 1) / s});
  return out;
}

int level_for_box(const cv::Rect2f& box, const std::vector<LevelGrid>& grids) {
  const float half = std::max(box.width, box.height) / 2;
  for (std::size_t l = 0; l + 1 < grids.size(); ++l)
    if (half <= 7.f * static_cast<float>(grids[l].stride)) return static_cast<int>(l);
  return static_cast<int>(grids.size()) - 1;
}

std::vector<std::vector<CellTarget>> assign_targets(const std::vector<TruthBox>& boxes, std::uint8_t labelled,
                                                    const std::vector<LevelGrid>& grids) {
  std::vector<std::vector<CellTarget>> out;
  std::vector<std::vector<float>> owner_area;
  for (const auto& g : grids) {
    CellTarget background;
    background.labelled = labelled;
    out.emplace_back(static_cast<std::size_t>(g.cells()), background);
    owner_area.emplace_back(static_cast<std::size_t>(g.cells()), std::numeric_limits<float>::infinity());
  }
  for (const auto& b : boxes) {
    if (b.cls < 0 || b.cls > 7 || !(labelled >> b.cls & 1) || b.box.width <= 0 || b.box.height <= 0) continue;
    const int l = level_for_box(b.box, grids);
    const LevelGrid& g = grids[static_cast<std::size_t>(l)];
    const float s = static_cast<float>(g.stride), radius = 2.5f * s;
    const float bx = b.box.x + b.box.width / 2, by = b.box.y + b.box.height / 2;
    const float area = b.box.area();
    auto claim = [&](int i, int j) {
      const std::size_t k = static_cast<std::size_t>(j) * g.width + i;
      if (area >= owner_area[l][k]) return;
      owner_area[l][k] = area;
      const float cx = (i + 0.5f) * s, cy = (j + 0.5f) * s;
      CellTarget& t = out[l][k];
      t.cls = static_cast<std::int8_t>(b.cls);
      t.dist[0] = std::max(0.f, cx - b.box.x) / s;
      t.dist[1] = std::max(0.f, cy - b.box.y) / s;
      t.dist[2] = std::max(0.f, b.box.x + b.box.width - cx) / s;
      t.dist[3] = std::max(0.f, b.box.y + b.box.height - cy) / s;
    };
    bool any = false;
    const int i0 = std::max(0, static_cast<int>(std::floor((b.box.x) / s))), i1 = std::min(g.width - 1, static_cast<int>((b.box.x + b.box.width) / s));
    const int j0 = std::max(0, static_cast<int>(std::floor((b.box.y) / s))), j1 = std::min(g.height - 1, static_cast<int>((b.box.y + b.box.height) / s));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const float cx = (i + 0.5f) * s, cy = (j + 0.5f) * s;
        if (!b.box.contains(cv::Point2f(cx, cy)) || std::abs(cx - bx) > radius || std::abs(cy - by) > radius) continue;
        claim(i, j);
        any = true;
      }
    if (!any)
      claim(std::clamp(static_cast<int>(bx / s), 0, g.width - 1), std::clamp(static_cast<int>(by / s), 0, g.height - 1));
  }
  return out;
}

}  // namespace startle::detector::head
