// Element-wise training layers: ReLU on conv maps, LeakyReLU and inverted dropout on dense rows.
#pragma once
#include <random>

#include "models/sound/train/pool_layers.hpp"

namespace startle::sound::train {

template <typename S>
class ReluLayer {
 public:
  Tensor4<S> forward(const Tensor4<S>& x) {
    Tensor4<S> y = x;
    mask_.assign(x.v.size(), 0);
    for (std::size_t k = 0; k < y.v.size(); ++k) {
      if (y.v[k] > S(0)) mask_[k] = 1;
      else y.v[k] = S(0);
    }
    return y;
  }
  Tensor4<S> backward(const Tensor4<S>& dy) {
    Tensor4<S> dx = dy;
    for (std::size_t k = 0; k < dx.v.size(); ++k)
      if (!mask_[k]) dx.v[k] = S(0);
    return dx;
  }

 private:
  std::vector<unsigned char> mask_;
};

template <typename S>
class LeakyReluLayer {
 public:
  explicit LeakyReluLayer(S slope) : slope_(slope) {}
  RowMatrixT<S> forward(const RowMatrixT<S>& x) {
    x_ = x;
    return x.unaryExpr([this](S v) { return v > S(0) ? v : slope_ * v; });
  }
  RowMatrixT<S> backward(const RowMatrixT<S>& dy) const {
    return dy.binaryExpr(x_, [this](S g, S v) { return v > S(0) ? g : slope_ * g; });
  }

 private:
  S slope_;
  RowMatrixT<S> x_;
};

template <typename S>
class DropoutLayer {
 public:
  explicit DropoutLayer(double rate) : rate_(rate) {}
  RowMatrixT<S> forward(const RowMatrixT<S>& x, bool training, std::mt19937& rng) {
    if (!training || rate_ <= 0) {
      mask_ = RowMatrixT<S>::Ones(x.rows(), x.cols());
      return x;
    }
    std::bernoulli_distribution keep(1.0 - rate_);
    mask_.resize(x.rows(), x.cols());
    const S scale = static_cast<S>(1.0 / (1.0 - rate_));
    for (Eigen::Index k = 0; k < mask_.size(); ++k) mask_.data()[k] = keep(rng) ? scale : S(0);
    return x.cwiseProduct(mask_);
  }
  RowMatrixT<S> backward(const RowMatrixT<S>& dy) const { return dy.cwiseProduct(mask_); }

 private:
  double rate_;
  RowMatrixT<S> mask_;
};

}  // namespace startle::sound::train
