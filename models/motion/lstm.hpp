// A batched single-direction LSTM layer (forward pass with a trace, and its exact backward
// pass), templated on the scalar so training runs in float and gradient checks in double.
// Weights are views into a flat parameter vector so the optimiser sees one contiguous block.
#pragma once
#include <Eigen/Core>

namespace startle::motion {

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// Gate order in W, U, b: input, forget, cell candidate, output (each `hidden` rows).
template <typename S>
struct LstmWeights {
  Eigen::Map<const Mat<S>> W;  // 4H × I
  Eigen::Map<const Mat<S>> U;  // 4H × H
  Eigen::Map<const Vec<S>> b;  // 4H
  int hidden() const { return static_cast<int>(U.cols()); }
};

template <typename S>
struct LstmGrads {
  Eigen::Map<Mat<S>> W;
  Eigen::Map<Mat<S>> U;
  Eigen::Map<Vec<S>> b;
};

// Everything the backward pass needs. Column t*batch + j holds step t of sequence j.
template <typename S>
struct LstmTrace {
  int steps = 0, batch = 0;
  Mat<S> x;      // I × steps·batch
  Mat<S> gates;  // 4H × steps·batch, activated
  Mat<S> c, tc, h, hm;  // H × steps·batch; hm = masked previous hidden state fed to U
  Mat<S> mask;   // H × batch recurrent-dropout mask (empty = none)
};

template <typename S, typename Derived>
inline void sigmoid_in_place(Eigen::MatrixBase<Derived>&& z) {
  z = (S(1) / (S(1) + (-z.array()).exp())).matrix();
}

// Runs the layer over x (I × steps·batch) from a zero state. `mask` (H × batch) multiplies the
// previous hidden state before the recurrent product (variational recurrent dropout); pass an
// empty matrix for none.
template <typename S>
void lstm_forward(const LstmWeights<S>& w, const Mat<S>& x, int steps, int batch, const Mat<S>& mask,
                  LstmTrace<S>& tr) {
  const int H = w.hidden();
  tr.steps = steps;
  tr.batch = batch;
  tr.x = x;
  tr.mask = mask;
  tr.gates.noalias() = w.W * x;
  tr.gates.colwise() += w.b;
  tr.c.resize(H, steps * batch);
  tr.tc.resize(H, steps * batch);
  tr.h.resize(H, steps * batch);
  tr.hm.resize(H, steps * batch);
  for (int t = 0; t < steps; ++t) {
    const int col = t * batch;
    auto hm = tr.hm.middleCols(col, batch);
    if (t == 0) hm.setZero();
    else if (mask.size() > 0) hm = tr.h.middleCols(col - batch, batch).cwiseProduct(mask);
    else hm = tr.h.middleCols(col - batch, batch);
    auto z = tr.gates.middleCols(col, batch);
    if (t > 0) z.noalias() += w.U * hm;
    sigmoid_in_place<S>(z.topRows(2 * H));
    z.middleRows(2 * H, H) = z.middleRows(2 * H, H).array().tanh().matrix();
    sigmoid_in_place<S>(z.bottomRows(H));
    auto c = tr.c.middleCols(col, batch);
    c = z.topRows(H).cwiseProduct(z.middleRows(2 * H, H));
    if (t > 0) c += z.middleRows(H, H).cwiseProduct(tr.c.middleCols(col - batch, batch));
    tr.tc.middleCols(col, batch) = c.array().tanh().matrix();
    tr.h.middleCols(col, batch) = z.bottomRows(H).cwiseProduct(tr.tc.middleCols(col, batch));
  }
}

// Back-propagates dh (H × steps·batch: the loss gradient w.r.t. every output h_t; zeros where
// an output is unused) and ADDS the weight gradients into g. If dx is non-null it receives
// the gradient w.r.t. the inputs.
template <typename S>
void lstm_backward(const LstmWeights<S>& w, const LstmTrace<S>& tr, const Mat<S>& dh, LstmGrads<S>& g,
                   Mat<S>* dx = nullptr) {
  const int H = w.hidden();
  const int B = tr.batch;
  Mat<S> dz(4 * H, tr.steps * B);
  Mat<S> dh_next = Mat<S>::Zero(H, B);
  Mat<S> dc_next = Mat<S>::Zero(H, B);
  Mat<S> dhh(H, B), dc(H, B);
  for (int t = tr.steps - 1; t >= 0; --t) {
    const int col = t * B;
    const auto gates = tr.gates.middleCols(col, B);
    const auto i = gates.topRows(H).array();
    const auto f = gates.middleRows(H, H).array();
    const auto gg = gates.middleRows(2 * H, H).array();
    const auto o = gates.bottomRows(H).array();
    const auto tc = tr.tc.middleCols(col, B).array();
    dhh = dh.middleCols(col, B) + dh_next;
    dc = dc_next + (dhh.array() * o * (S(1) - tc.square())).matrix();
    auto d = dz.middleCols(col, B);
    d.topRows(H) = (dc.array() * gg * i * (S(1) - i)).matrix();
    if (t > 0) d.middleRows(H, H) = (dc.array() * tr.c.middleCols(col - B, B).array() * f * (S(1) - f)).matrix();
    else d.middleRows(H, H).setZero();
    d.middleRows(2 * H, H) = (dc.array() * i * (S(1) - gg.square())).matrix();
    d.bottomRows(H) = (dhh.array() * tc * o * (S(1) - o)).matrix();
    dc_next = (dc.array() * f).matrix();
    if (t > 0) {
      dh_next.noalias() = w.U.transpose() * d;
      if (tr.mask.size() > 0) dh_next = dh_next.cwiseProduct(tr.mask);
    }
  }
  g.W.noalias() += dz * tr.x.transpose();
  g.U.noalias() += dz * tr.hm.transpose();
  g.b += dz.rowwise().sum();
  if (dx) dx->noalias() = w.W.transpose() * dz;
}

}  // namespace startle::motion
