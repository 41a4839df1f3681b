#include "models/detector/head/head_loss.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace startle::detector::head {
namespace {

// Focal loss of one logit z with target y in {0, 1} and its derivative d/dz, in a form that is
// stable for large |z| (log sigma(z) = -softplus(-z)).
void focal(float z, bool positive, const LossOptions& o, double& loss, float& grad) {
  const double zd = positive ? z : -z;  // the loss of (z, y=0) is the loss of (-z, y=1) with 1 - alpha
  const double a = positive ? o.alpha : 1.0 - o.alpha;
  const double p = 1.0 / (1.0 + std::exp(-zd));                                // p_t
  const double log_p = zd >= 0 ? -std::log1p(std::exp(-zd)) : zd - std::log1p(std::exp(zd));  // log p_t
  const double q = 1.0 - p;
  const double qg = std::pow(q, o.gamma);
  loss = -a * qg * log_p;
  // d/dzd [-(1-p)^g log p] = g p (1-p)^g log p - (1-p)^(g+1)
  const double d = a * (o.gamma * p * qg * log_p - qg * q);
  grad = static_cast<float>(positive ? d : -d);
}

}  // namespace

LossParts head_loss(const Matrix& out, const std::vector<CellTarget>& targets, const HeadShape& shape, const LossOptions& o,
                    double normaliser, Matrix* d_out) {
  if (out.rows() != shape.outputs() || static_cast<std::size_t>(out.cols()) != targets.size())
    throw std::logic_error("head_loss: outputs and targets do not match");
  const int nc = shape.classes, bins = shape.bins();
  const double norm = 1.0 / std::max(1.0, normaliser);
  if (d_out) d_out->setZero(out.rows(), out.cols());
  LossParts parts;
  std::vector<double> soft(static_cast<std::size_t>(bins));
  for (Eigen::Index j = 0; j < out.cols(); ++j) {
    const CellTarget& t = targets[static_cast<std::size_t>(j)];
    const float* z = out.col(j).data();
    for (int c = 0; c < nc; ++c) {
      if (!(t.labelled >> c & 1)) continue;
      double l = 0;
      float g = 0;
      focal(z[c], t.cls == c, o, l, g);
      parts.cls += l * norm;
      if (d_out) (*d_out)(c, j) = static_cast<float>(g * norm);
    }
    if (t.cls < 0 || !(t.labelled >> t.cls & 1)) continue;
    const double w = o.box_weight * 0.25 * norm;
    for (int side = 0; side < 4; ++side) {
      const float* logits = z + nc + side * bins;
      const double target = std::clamp<double>(t.dist[side], 0.0, bins - 1 - 1e-4);
      const int left = static_cast<int>(target);
      const double w_left = left + 1 - target, w_right = target - left;
      double mx = logits[0];
      for (int b = 1; b < bins; ++b) mx = std::max<double>(mx, logits[b]);
      double sum = 0;
      for (int b = 0; b < bins; ++b) sum += soft[static_cast<std::size_t>(b)] = std::exp(logits[b] - mx);
      const double log_sum = std::log(sum) + mx;
      parts.box += w * (w_left * (log_sum - logits[left]) + w_right * (log_sum - logits[left + 1]));
      if (!d_out) continue;
      for (int b = 0; b < bins; ++b) {
        double g = soft[static_cast<std::size_t>(b)] / sum;
        if (b == left) g -= w_left;
        if (b == left + 1) g -= w_right;
        (*d_out)(nc + side * bins + b, j) = static_cast<float>(w * g);
      }
    }
  }
  return parts;
}

}  // namespace startle::detector::head
