// Per-channel batch normalisation for conv activations: batch statistics while training,
// running statistics in eval mode (these are what gets folded into the conv for inference).
#pragma once
#include <cmath>

#include "models/sound/train/tensor4.hpp"

namespace startle::sound::train {

template <typename S>
class BatchNormLayer {
 public:
  explicit BatchNormLayer(int c, S momentum = S(0.1), S eps = S(1e-5))
      : c_(c), momentum_(momentum), eps_(eps), gamma_(c, S(1)), beta_(c, S(0)), dgamma_(c), dbeta_(c), mean_(c, S(0)), var_(c, S(1)) {}

  Tensor4<S> forward(const Tensor4<S>& x, bool training) {
    Tensor4<S> y(x.n, x.c, x.h, x.w);
    const std::size_t hw = static_cast<std::size_t>(x.h) * x.w;
    const double m = static_cast<double>(x.n) * hw;
    xhat_ = Tensor4<S>(x.n, x.c, x.h, x.w);
    inv_std_.assign(c_, S(0));
    for (int ch = 0; ch < c_; ++ch) {
      double mean = mean_[ch], var = var_[ch];
      if (training) {
        double s = 0, s2 = 0;
        for (int i = 0; i < x.n; ++i) {
          const S* p = x.sample(i) + ch * hw;
          for (std::size_t k = 0; k < hw; ++k) s += p[k];
        }
        mean = s / m;
        for (int i = 0; i < x.n; ++i) {
          const S* p = x.sample(i) + ch * hw;
          for (std::size_t k = 0; k < hw; ++k) s2 += (p[k] - mean) * (p[k] - mean);
        }
        var = s2 / m;
        mean_[ch] = static_cast<S>((1 - momentum_) * mean_[ch] + momentum_ * mean);
        var_[ch] = static_cast<S>((1 - momentum_) * var_[ch] + momentum_ * var * m / std::max(1.0, m - 1));
      }
      const double inv = 1.0 / std::sqrt(var + eps_);
      inv_std_[ch] = static_cast<S>(inv);
      for (int i = 0; i < x.n; ++i) {
        const S* p = x.sample(i) + ch * hw;
        S* xh = xhat_.sample(i) + ch * hw;
        S* q = y.sample(i) + ch * hw;
        for (std::size_t k = 0; k < hw; ++k) {
          xh[k] = static_cast<S>((p[k] - mean) * inv);
          q[k] = gamma_[ch] * xh[k] + beta_[ch];
        }
      }
    }
    training_ = training;
    return y;
  }

  Tensor4<S> backward(const Tensor4<S>& dy) {
    Tensor4<S> dx(dy.n, dy.c, dy.h, dy.w);
    const std::size_t hw = static_cast<std::size_t>(dy.h) * dy.w;
    const double m = static_cast<double>(dy.n) * hw;
    for (int ch = 0; ch < c_; ++ch) {
      double sum_dy = 0, sum_dy_xhat = 0;
      for (int i = 0; i < dy.n; ++i) {
        const S* g = dy.sample(i) + ch * hw;
        const S* xh = xhat_.sample(i) + ch * hw;
        for (std::size_t k = 0; k < hw; ++k) {
          sum_dy += g[k];
          sum_dy_xhat += g[k] * xh[k];
        }
      }
      dgamma_[ch] += static_cast<S>(sum_dy_xhat);
      dbeta_[ch] += static_cast<S>(sum_dy);
      const double scale = gamma_[ch] * inv_std_[ch];
      for (int i = 0; i < dy.n; ++i) {
        const S* g = dy.sample(i) + ch * hw;
        const S* xh = xhat_.sample(i) + ch * hw;
        S* d = dx.sample(i) + ch * hw;
        for (std::size_t k = 0; k < hw; ++k)
          d[k] = training_ ? static_cast<S>(scale * (g[k] - sum_dy / m - xh[k] * sum_dy_xhat / m)) : static_cast<S>(scale * g[k]);
      }
    }
    return dx;
  }

  void params(std::vector<ParamRef<S>>& out, const std::string& prefix) {
    out.push_back({prefix + ".gamma", &gamma_, &dgamma_, false});
    out.push_back({prefix + ".beta", &beta_, &dbeta_, false});
  }
  const std::vector<S>& gamma() const { return gamma_; }
  const std::vector<S>& beta() const { return beta_; }
  const std::vector<S>& running_mean() const { return mean_; }
  const std::vector<S>& running_var() const { return var_; }
  std::vector<S>& running_mean() { return mean_; }
  std::vector<S>& running_var() { return var_; }
  S eps() const { return eps_; }

 private:
  int c_;
  S momentum_, eps_;
  std::vector<S> gamma_, beta_, dgamma_, dbeta_, mean_, var_;
  Tensor4<S> xhat_;
  std::vector<S> inv_std_;
  bool training_ = true;
};

}  // namespace startle::sound::train
