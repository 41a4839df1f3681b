// Softmax cross-entropy against target distributions (one-hot for labelled clips, uniform for
// background "outlier exposure" crops), with per-row weights; returns the loss and d/dlogits.
#pragma once
#include <cmath>

#include "models/sound/train/pool_layers.hpp"

namespace startle::sound::train {

template <typename S>
S softmax_cross_entropy(const RowMatrixT<S>& logits, const RowMatrixT<S>& targets, const std::vector<S>& row_weights, RowMatrixT<S>& dlogits) {
  dlogits.resize(logits.rows(), logits.cols());
  double total_w = 0, loss = 0;
  for (Eigen::Index i = 0; i < logits.rows(); ++i) total_w += row_weights[i];
  if (total_w <= 0) total_w = 1;
  for (Eigen::Index i = 0; i < logits.rows(); ++i) {
    const S m = logits.row(i).maxCoeff();
    double z = 0;
    for (Eigen::Index c = 0; c < logits.cols(); ++c) z += std::exp(static_cast<double>(logits(i, c) - m));
    const double log_z = std::log(z) + m;
    for (Eigen::Index c = 0; c < logits.cols(); ++c) {
      const double logp = logits(i, c) - log_z;
      loss -= row_weights[i] * targets(i, c) * logp;
      dlogits(i, c) = static_cast<S>(row_weights[i] * (std::exp(logp) - targets(i, c)) / total_w);
    }
  }
  return static_cast<S>(loss / total_w);
}

}  // namespace startle::sound::train
