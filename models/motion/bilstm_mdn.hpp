// The progressive BiLSTM-MDN of the paper: a single bidirectional many-to-one LSTM layer over
// the last `window` frames (12 coordinates + progress), whose two final states feed an MDN
// head predicting the next frame. All parameters live in one flat vector (see ParamLayout).
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>

#include "models/motion/lstm.hpp"
#include "models/motion/mdn.hpp"

namespace startle::motion {

struct NetShape {
  int input = 13;     // 12 coordinates + progress; the output has the same layout
  int hidden = 64;    // per direction
  int mixtures = 15;
  int window = 20;
  MdnLayout mdn() const { return {mixtures, input}; }
  std::size_t lstm_size() const { return std::size_t(4) * hidden * (input + hidden + 1); }
  std::size_t head_rows() const { return static_cast<std::size_t>(mdn().rows()); }
  std::size_t param_count() const { return 2 * lstm_size() + head_rows() * (2 * hidden + 1); }
  // Offsets of each block in the flat vector.
  std::size_t fwd() const { return 0; }
  std::size_t bwd() const { return lstm_size(); }
  std::size_t head_w() const { return 2 * lstm_size(); }
  std::size_t head_b() const { return head_w() + head_rows() * 2 * hidden; }
  void validate() const {
    if (input < 1 || input > 64 || hidden < 1 || hidden > 1024 || mixtures < 1 || mixtures > 64 || window < 2 ||
        window > 1000)
      throw std::invalid_argument("motion network shape out of range");
  }
};

template <typename S>
LstmWeights<S> lstm_view(const NetShape& n, const S* theta, std::size_t offset) {
  const int H = n.hidden, I = n.input;
  const S* p = theta + offset;
  return {Eigen::Map<const Mat<S>>(p, 4 * H, I), Eigen::Map<const Mat<S>>(p + 4 * H * I, 4 * H, H),
          Eigen::Map<const Vec<S>>(p + 4 * H * (I + H), 4 * H)};
}

template <typename S>
LstmGrads<S> lstm_grad_view(const NetShape& n, S* grad, std::size_t offset) {
  const int H = n.hidden, I = n.input;
  S* p = grad + offset;
  return {Eigen::Map<Mat<S>>(p, 4 * H, I), Eigen::Map<Mat<S>>(p + 4 * H * I, 4 * H, H),
          Eigen::Map<Vec<S>>(p + 4 * H * (I + H), 4 * H)};
}

// Reverses the step order of x (I × steps·batch).
template <typename S>
Mat<S> reverse_steps(const Mat<S>& x, int steps, int batch) {
  Mat<S> r(x.rows(), x.cols());
  for (int t = 0; t < steps; ++t) r.middleCols((steps - 1 - t) * batch, batch) = x.middleCols(t * batch, batch);
  return r;
}

// Forward state kept for the backward pass.
template <typename S>
struct BiLstmMdnTrace {
  LstmTrace<S> fwd, bwd;
  Mat<S> features;  // 2H × B: [h_fwd(last); h_bwd(last processed = first frame)]
  Mat<S> out;       // head output, rows × B
  Mat<S> base;      // D × B: last input frame (μ offsets are relative to it)
};

// x: windows (I × window·B), step-major columns. Masks: H × B, or empty for none (inference).
template <typename S>
void bilstm_mdn_forward(const NetShape& n, const S* theta, const Mat<S>& x, int batch, const Mat<S>& mask_fwd,
                        const Mat<S>& mask_bwd, BiLstmMdnTrace<S>& tr) {
  const int T = n.window, H = n.hidden;
  lstm_forward(lstm_view(n, theta, n.fwd()), x, T, batch, mask_fwd, tr.fwd);
  lstm_forward(lstm_view(n, theta, n.bwd()), reverse_steps(x, T, batch), T, batch, mask_bwd, tr.bwd);
  tr.features.resize(2 * H, batch);
  tr.features.topRows(H) = tr.fwd.h.rightCols(batch);
  tr.features.bottomRows(H) = tr.bwd.h.rightCols(batch);
  const Eigen::Map<const Mat<S>> Wo(theta + n.head_w(), n.head_rows(), 2 * H);
  const Eigen::Map<const Vec<S>> bo(theta + n.head_b(), n.head_rows());
  tr.out.noalias() = Wo * tr.features;
  tr.out.colwise() += bo;
  tr.base = x.rightCols(batch);
}

// Back-propagates dfeat (2H × B, gradient w.r.t. the concatenated final states) through both
// directions, ADDING into grad.
template <typename S>
void bilstm_backward(const NetShape& n, const S* theta, const BiLstmMdnTrace<S>& tr, const Mat<S>& dfeat, S* grad) {
  const int T = n.window, H = n.hidden;
  const int batch = static_cast<int>(dfeat.cols());
  Mat<S> dh = Mat<S>::Zero(H, T * batch);
  dh.rightCols(batch) = dfeat.topRows(H);
  auto gf = lstm_grad_view(n, grad, n.fwd());
  lstm_backward(lstm_view(n, theta, n.fwd()), tr.fwd, dh, gf);
  dh.rightCols(batch) = dfeat.bottomRows(H);
  auto gb = lstm_grad_view(n, grad, n.bwd());
  lstm_backward(lstm_view(n, theta, n.bwd()), tr.bwd, dh, gb);
}

// Sum of NLL over the batch; if grad is non-null, ADDS d(sum)/dθ into it.
template <typename S>
S bilstm_mdn_loss(const NetShape& n, const S* theta, const Mat<S>& x, const Mat<S>& y, int batch,
                  const Mat<S>& mask_fwd, const Mat<S>& mask_bwd, S* grad) {
  BiLstmMdnTrace<S> tr;
  bilstm_mdn_forward(n, theta, x, batch, mask_fwd, mask_bwd, tr);
  if (!grad) return mdn_nll<S>(n.mdn(), tr.out, tr.base, y, nullptr);
  Mat<S> dout;
  const S loss = mdn_nll<S>(n.mdn(), tr.out, tr.base, y, &dout);
  const int H = n.hidden;
  const Eigen::Map<const Mat<S>> Wo(theta + n.head_w(), n.head_rows(), 2 * H);
  Eigen::Map<Mat<S>>(grad + n.head_w(), n.head_rows(), 2 * H).noalias() += dout * tr.features.transpose();
  Eigen::Map<Vec<S>>(grad + n.head_b(), n.head_rows()) += dout.rowwise().sum();
  const Mat<S> dfeat = Wo.transpose() * dout;
  bilstm_backward(n, theta, tr, dfeat, grad);
  return loss;
}

}  // namespace startle::motion
