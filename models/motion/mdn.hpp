// The mixture-density output head: K diagonal Gaussians over a D-dimensional target, with
// mixing weights α = softmax(logits), means μ = base + raw (base = the window's last frame, so
// the net predicts the next frame as an offset) and σ = exp(s). Negative log-likelihood and
// its exact gradient w.r.t. the raw head outputs.
#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>

#include "models/motion/lstm.hpp"

namespace startle::motion {

// Row layout of one head-output column (K + 2·K·D rows): logits[K], μ[k·D + d], s[k·D + d].
struct MdnLayout {
  int mixtures = 15;
  int dim = 13;
  int rows() const { return mixtures + 2 * mixtures * dim; }
  int mu(int k, int d) const { return mixtures + k * dim + d; }
  int log_sigma(int k, int d) const { return mixtures + mixtures * dim + k * dim + d; }
};

// Keeps exp() finite; values beyond never occur in a sane model, and the gradient is zero there.
constexpr double kMinLogSigma = -9.0;
constexpr double kMaxLogSigma = 6.0;

// Sum over columns of −log p(y | head output). out: rows() × B, base/y: D × B. If dout is
// non-null it receives d(sum)/d(out).
template <typename S>
S mdn_nll(const MdnLayout& L, const Mat<S>& out, const Mat<S>& base, const Mat<S>& y, Mat<S>* dout) {
  const int K = L.mixtures, D = L.dim;
  const int B = static_cast<int>(out.cols());
  if (dout) dout->setZero(out.rows(), B);
  const S half_log_2pi = static_cast<S>(0.5 * std::log(2.0 * std::numbers::pi));
  S total = 0;
  Vec<S> log_alpha(K), log_n(K), post(K);
  for (int b = 0; b < B; ++b) {
    const S max_logit = out.col(b).head(K).maxCoeff();
    S sum = 0;
    for (int k = 0; k < K; ++k) sum += std::exp(out(k, b) - max_logit);
    const S log_z = max_logit + std::log(sum);
    for (int k = 0; k < K; ++k) {
      log_alpha(k) = out(k, b) - log_z;
      S ln = 0;
      for (int d = 0; d < D; ++d) {
        const S s = std::clamp(out(L.log_sigma(k, d), b), S(kMinLogSigma), S(kMaxLogSigma));
        const S z = (y(d, b) - base(d, b) - out(L.mu(k, d), b)) * std::exp(-s);
        ln += -S(0.5) * z * z - s - half_log_2pi;
      }
      log_n(k) = ln;
    }
    post = log_alpha + log_n;
    const S m = post.maxCoeff();
    const S lse = m + std::log((post.array() - m).exp().sum());
    total -= lse;
    if (!dout) continue;
    post = (post.array() - lse).exp().matrix();  // responsibilities γ_k
    for (int k = 0; k < K; ++k) {
      (*dout)(k, b) = std::exp(log_alpha(k)) - post(k);
      for (int d = 0; d < D; ++d) {
        const S raw_s = out(L.log_sigma(k, d), b);
        const S s = std::clamp(raw_s, S(kMinLogSigma), S(kMaxLogSigma));
        const S inv = std::exp(-s);
        const S z = (y(d, b) - base(d, b) - out(L.mu(k, d), b)) * inv;
        (*dout)(L.mu(k, d), b) = -post(k) * z * inv;
        (*dout)(L.log_sigma(k, d), b) = (raw_s == s) ? post(k) * (S(1) - z * z) : S(0);
      }
    }
  }
  return total;
}

}  // namespace startle::motion
