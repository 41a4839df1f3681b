// The head's training loss on a batch of cells: sigmoid focal loss (RetinaNet; alpha 0.25,
// gamma 2) on every class the cell's image labels, plus distribution focal loss (GFL) on the four
// side distances of positive cells. A class the image's source does not label is masked: it adds
// no loss and gets no gradient anywhere in that image (a window in a door-only photo is unknown,
// not background).
#pragma once
#include <cstdint>
#include <vector>

#include "models/detector/head/gfl_head.hpp"

namespace startle::detector::head {

struct CellTarget {
  std::int8_t cls = -1;        // positive for this class, or -1 (background)
  std::uint8_t labelled = 0;   // bit c: the image labels class c
  float dist[4] = {0, 0, 0, 0};  // left, top, right, bottom, in stride units (positives only)
};

struct LossOptions {
  float alpha = 0.25f, gamma = 2.f;
  float box_weight = 1.f;  // DFL, averaged over the four sides
};

struct LossParts {
  double cls = 0, box = 0;
  double total() const { return cls + box; }
};

// `out`: outputs x cells raw head outputs; `targets`: one per column. The sum is divided by
// `normaliser` (the batch's positive count, at least 1). Writes d loss / d out when `d_out`.
LossParts head_loss(const Matrix& out, const std::vector<CellTarget>& targets, const HeadShape& shape, const LossOptions& options,
                    double normaliser, Matrix* d_out);

}  // namespace startle::detector::head
