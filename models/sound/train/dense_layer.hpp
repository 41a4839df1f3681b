// Trainable fully connected layer on [n][in] rows: y = x W^T + b.
#pragma once
#include <cmath>
#include <random>

#include "models/sound/train/pool_layers.hpp"

namespace startle::sound::train {

template <typename S>
class DenseLayer {
 public:
  using Matrix = RowMatrixT<S>;
  DenseLayer(int in, int out, std::mt19937& rng, double gain = 2.0) : in_(in), out_(out), w_(static_cast<std::size_t>(in) * out), b_(out, S(0)), dw_(w_.size()), db_(out) {
    std::normal_distribution<double> nd(0.0, std::sqrt(gain / in));
    for (auto& v : w_) v = static_cast<S>(nd(rng));
  }
  Matrix forward(const Matrix& x) {
    x_ = x;
    Matrix y = x * W().transpose();
    y.rowwise() += Eigen::Map<const Eigen::Matrix<S, 1, Eigen::Dynamic>>(b_.data(), out_);
    return y;
  }
  Matrix backward(const Matrix& dy) {
    Eigen::Map<Matrix>(dw_.data(), out_, in_).noalias() += dy.transpose() * x_;
    Eigen::Map<Eigen::Matrix<S, 1, Eigen::Dynamic>>(db_.data(), out_) += dy.colwise().sum();
    return dy * W();
  }
  void params(std::vector<ParamRef<S>>& out, const std::string& prefix) {
    out.push_back({prefix + ".weight", &w_, &dw_, true});
    out.push_back({prefix + ".bias", &b_, &db_, false});
  }
  const std::vector<S>& weight() const { return w_; }
  const std::vector<S>& bias() const { return b_; }

 private:
  Eigen::Map<const Matrix> W() const { return Eigen::Map<const Matrix>(w_.data(), out_, in_); }
  int in_, out_;
  std::vector<S> w_, b_, dw_, db_;
  Matrix x_;
};

}  // namespace startle::sound::train
