#include "models/detector/head/gfl_head.hpp"

#include <cmath>
#include <random>

namespace startle::detector::head {

std::size_t HeadWeights::parameter_count() const {
  std::size_t n = 0;
  for (const auto& l : levels) n += static_cast<std::size_t>(l.w1.size() + l.b1.size() + l.w2.size() + l.b2.size());
  return n;
}

HeadWeights init_head(const HeadShape& shape, unsigned seed) {
  std::mt19937 rng(seed);
  HeadWeights h;
  h.shape = shape;
  std::normal_distribution<float> n2(0.f, 0.01f);
  const float prior = -std::log((1 - 0.01f) / 0.01f);
  for (int l = 0; l < shape.levels; ++l) {
    LevelWeights w;
    const int channels = shape.channels_of(static_cast<std::size_t>(l));
    std::normal_distribution<float> n1(0.f, std::sqrt(2.f / static_cast<float>(channels)));
    w.w1 = Matrix(shape.hidden, channels);
    for (Eigen::Index i = 0; i < w.w1.size(); ++i) w.w1.data()[i] = n1(rng);
    w.b1 = Vector::Zero(shape.hidden);
    w.w2 = Matrix(shape.outputs(), shape.hidden);
    for (Eigen::Index i = 0; i < w.w2.size(); ++i) w.w2.data()[i] = n2(rng);
    w.b2 = Vector::Zero(shape.outputs());
    w.b2.head(shape.classes).setConstant(prior);
    h.levels.push_back(std::move(w));
  }
  return h;
}

void forward_level(const LevelWeights& w, const Matrix& x, LevelActivations& act) {
  act.z1.noalias() = w.w1 * x;
  act.z1.colwise() += w.b1;
  act.out.noalias() = w.w2 * act.z1.cwiseMax(0.f);
  act.out.colwise() += w.b2;
}

void backward_level(const LevelWeights& w, const Matrix& x, const LevelActivations& act, const Matrix& d_out, LevelWeights& grad) {
  const Matrix a = act.z1.cwiseMax(0.f);
  grad.w2.noalias() += d_out * a.transpose();
  grad.b2 += d_out.rowwise().sum();
  Matrix d_z1 = w.w2.transpose() * d_out;
  d_z1.array() *= (act.z1.array() > 0.f).cast<float>();
  grad.w1.noalias() += d_z1 * x.transpose();
  grad.b1 += d_z1.rowwise().sum();
}

LevelWeights zero_like(const LevelWeights& w) {
  return {Matrix::Zero(w.w1.rows(), w.w1.cols()), Vector::Zero(w.b1.size()), Matrix::Zero(w.w2.rows(), w.w2.cols()),
          Vector::Zero(w.b2.size())};
}

}  // namespace startle::detector::head
