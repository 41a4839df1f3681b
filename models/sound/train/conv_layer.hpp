// Trainable 3x3 "same" convolution (im2col + GEMM), forward and backward.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <random>

#include "models/sound/nn/im2col.hpp"
#include "models/sound/train/tensor4.hpp"

namespace startle::sound::train {

template <typename S>
class ConvLayer {
 public:
  using RowMatrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Map = Eigen::Map<RowMatrix>;
  using ConstMap = Eigen::Map<const RowMatrix>;

  ConvLayer(int cin, int cout, std::mt19937& rng) : cin_(cin), cout_(cout), w_(cout * cin * 9), b_(cout, S(0)), dw_(w_.size()), db_(cout) {
    std::normal_distribution<double> nd(0.0, std::sqrt(2.0 / (cin * 9)));  // He init for ReLU
    for (auto& v : w_) v = static_cast<S>(nd(rng));
  }

  Tensor4<S> forward(const Tensor4<S>& x) {
    x_ = x;
    Tensor4<S> y(x.n, cout_, x.h, x.w);
    const int hw = x.h * x.w;
    col_.resize(static_cast<std::size_t>(cin_) * 9 * hw);
    for (int i = 0; i < x.n; ++i) {
      nn::im2col(x.sample(i), cin_, x.h, x.w, 3, col_.data());
      Map out(y.sample(i), cout_, hw);
      out.noalias() = ConstMap(w_.data(), cout_, cin_ * 9) * ConstMap(col_.data(), cin_ * 9, hw);
      for (int o = 0; o < cout_; ++o) out.row(o).array() += b_[o];
    }
    return y;
  }

  Tensor4<S> backward(const Tensor4<S>& dy) {
    Tensor4<S> dx(x_.n, cin_, x_.h, x_.w);
    const int hw = x_.h * x_.w;
    std::vector<S> dcol(static_cast<std::size_t>(cin_) * 9 * hw);
    Map dw(dw_.data(), cout_, cin_ * 9);
    for (int i = 0; i < x_.n; ++i) {
      nn::im2col(x_.sample(i), cin_, x_.h, x_.w, 3, col_.data());
      ConstMap g(dy.sample(i), cout_, hw);
      dw.noalias() += g * ConstMap(col_.data(), cin_ * 9, hw).transpose();
      for (int o = 0; o < cout_; ++o) db_[o] += g.row(o).sum();
      Map(dcol.data(), cin_ * 9, hw).noalias() = ConstMap(w_.data(), cout_, cin_ * 9).transpose() * g;
      nn::col2im_add(dcol.data(), cin_, x_.h, x_.w, 3, dx.sample(i));
    }
    return dx;
  }

  void params(std::vector<ParamRef<S>>& out, const std::string& prefix) {
    out.push_back({prefix + ".weight", &w_, &dw_, true});
    out.push_back({prefix + ".bias", &b_, &db_, false});
  }
  int cin() const { return cin_; }
  int cout() const { return cout_; }
  const std::vector<S>& weight() const { return w_; }
  const std::vector<S>& bias() const { return b_; }

 private:
  int cin_, cout_;
  std::vector<S> w_, b_, dw_, db_;
  Tensor4<S> x_;
  std::vector<S> col_;
};

}  // namespace startle::sound::train
