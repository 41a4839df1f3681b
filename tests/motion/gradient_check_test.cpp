// Finite-difference checks (double precision, central differences) of every analytic
// gradient the motion trainer uses: LSTM, BiLSTM (both directions + dropout masks), MDN loss,
// and the whole BiLSTM-MDN loss.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "models/motion/bilstm_mdn.hpp"

namespace startle::motion {
namespace {

using Md = Mat<double>;
using Vd = Vec<double>;

Md random_matrix(int r, int c, std::mt19937_64& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  Md m(r, c);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
  return m;
}

Md random_mask(int r, int c, std::mt19937_64& rng, double drop) {
  std::bernoulli_distribution keep(1.0 - drop);
  Md m(r, c);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = keep(rng) ? 1.0 / (1.0 - drop) : 0.0;
  return m;
}

// Largest relative error |a − n| / max(|a|, |n|, floor) over all entries; n from the
// fourth-order central difference (truncation error O(h⁴), so h can stay large enough to
// keep round-off small).
double max_relative_error(const std::function<double(const Vd&)>& f, const Vd& x, const Vd& analytic) {
  const double h = 1e-4, floor = 1e-5;
  double worst = 0;
  Vd p = x;
  for (int i = 0; i < x.size(); ++i) {
    auto at = [&](double delta) {
      p(i) = x(i) + delta;
      const double v = f(p);
      p(i) = x(i);
      return v;
    };
    const double numeric = (8 * (at(h) - at(-h)) - (at(2 * h) - at(-2 * h))) / (12 * h);
    const double err = std::abs(numeric - analytic(i)) / std::max({std::abs(numeric), std::abs(analytic(i)), floor});
    worst = std::max(worst, err);
  }
  return worst;
}

NetShape small_shape() {
  NetShape n;
  n.input = 4;
  n.hidden = 5;
  n.mixtures = 3;
  n.window = 6;
  return n;
}

TEST(MotionGradients, LstmWeightsAndInputs) {
  std::mt19937_64 rng(3);
  const NetShape n = small_shape();
  const int B = 3, T = n.window, H = n.hidden;
  Vd theta = random_matrix(static_cast<int>(n.lstm_size()), 1, rng, 0.4);
  const Md x = random_matrix(n.input, T * B, rng);
  const Md r = random_matrix(H, T * B, rng);  // loss = Σ r ⊙ h over every step
  const Md mask = random_mask(H, B, rng, 0.4);
  auto loss = [&](const Vd& th, const Md& xx) {
    LstmTrace<double> tr;
    lstm_forward(lstm_view(n, th.data(), 0), xx, T, B, mask, tr);
    return tr.h.cwiseProduct(r).sum();
  };
  LstmTrace<double> tr;
  lstm_forward(lstm_view(n, theta.data(), 0), x, T, B, mask, tr);
  Vd grad = Vd::Zero(theta.size());
  auto g = lstm_grad_view(n, grad.data(), 0);
  Md dx;
  lstm_backward(lstm_view(n, theta.data(), 0), tr, r, g, &dx);
  EXPECT_LE(max_relative_error([&](const Vd& th) { return loss(th, x); }, theta, grad), 1e-5);
  const Vd xflat = Eigen::Map<const Vd>(x.data(), x.size());
  const Vd dxflat = Eigen::Map<const Vd>(dx.data(), dx.size());
  EXPECT_LE(max_relative_error([&](const Vd& xf) { return loss(theta, Eigen::Map<const Md>(xf.data(), x.rows(), x.cols())); },
                               xflat, dxflat),
            1e-5);
}

TEST(MotionGradients, LstmGradientIsNotTrivial) {
  // Guards the check above: a wrong backward (here: sign-flipped) must fail it.
  std::mt19937_64 rng(4);
  const NetShape n = small_shape();
  const int B = 2, T = n.window, H = n.hidden;
  Vd theta = random_matrix(static_cast<int>(n.lstm_size()), 1, rng, 0.4);
  const Md x = random_matrix(n.input, T * B, rng);
  const Md r = random_matrix(H, T * B, rng);
  LstmTrace<double> tr;
  lstm_forward(lstm_view(n, theta.data(), 0), x, T, B, Md(), tr);
  Vd grad = Vd::Zero(theta.size());
  auto g = lstm_grad_view(n, grad.data(), 0);
  lstm_backward(lstm_view(n, theta.data(), 0), tr, r, g);
  auto loss = [&](const Vd& th) {
    LstmTrace<double> t2;
    lstm_forward(lstm_view(n, th.data(), 0), x, T, B, Md(), t2);
    return t2.h.cwiseProduct(r).sum();
  };
  EXPECT_GT(grad.norm(), 1e-3);
  EXPECT_GT(max_relative_error(loss, theta, -grad), 0.5);
}

TEST(MotionGradients, BiLstmFinalStates) {
  std::mt19937_64 rng(5);
  const NetShape n = small_shape();
  const int B = 3;
  Vd theta = random_matrix(static_cast<int>(n.param_count()), 1, rng, 0.4);
  const Md x = random_matrix(n.input, n.window * B, rng);
  const Md r = random_matrix(2 * n.hidden, B, rng);
  const Md mf = random_mask(n.hidden, B, rng, 0.4), mb = random_mask(n.hidden, B, rng, 0.4);
  auto loss = [&](const Vd& th) {
    BiLstmMdnTrace<double> tr;
    bilstm_mdn_forward(n, th.data(), x, B, mf, mb, tr);
    return tr.features.cwiseProduct(r).sum();
  };
  BiLstmMdnTrace<double> tr;
  bilstm_mdn_forward(n, theta.data(), x, B, mf, mb, tr);
  Vd grad = Vd::Zero(theta.size());
  bilstm_backward(n, theta.data(), tr, r, grad.data());
  // The head weights do not touch the features: their gradient must be exactly zero.
  EXPECT_EQ(grad.tail(static_cast<Eigen::Index>(n.param_count() - n.head_w())).norm(), 0.0);
  EXPECT_GT(grad.head(static_cast<Eigen::Index>(n.bwd())).norm(), 1e-3);
  EXPECT_GT(grad.segment(static_cast<Eigen::Index>(n.bwd()), static_cast<Eigen::Index>(n.lstm_size())).norm(), 1e-3);
  EXPECT_LE(max_relative_error(loss, theta, grad), 1e-5);
}

TEST(MotionGradients, MdnLoss) {
  std::mt19937_64 rng(6);
  const MdnLayout L{4, 3};
  const int B = 5;
  const Md out = random_matrix(L.rows(), B, rng, 0.7);
  const Md base = random_matrix(L.dim, B, rng), y = random_matrix(L.dim, B, rng);
  Md dout;
  mdn_nll<double>(L, out, base, y, &dout);
  const Vd flat = Eigen::Map<const Vd>(out.data(), out.size());
  const Vd dflat = Eigen::Map<const Vd>(dout.data(), dout.size());
  auto loss = [&](const Vd& o) { return mdn_nll<double>(L, Eigen::Map<const Md>(o.data(), out.rows(), B), base, y, nullptr); };
  EXPECT_LE(max_relative_error(loss, flat, dflat), 1e-5);
}

TEST(MotionGradients, MdnLossMatchesDirectDensity) {
  // Independent computation: the mixture density evaluated term by term.
  const MdnLayout L{2, 1};
  Md out(L.rows(), 1);
  out << 0.3, -0.2, 0.5, -1.0, 0.1, -0.4;  // logits, μ raw, log σ
  Md base(1, 1), y(1, 1);
  base << 1.0;
  y << 1.2;
  const double a0 = std::exp(0.3) / (std::exp(0.3) + std::exp(-0.2)), a1 = 1 - a0;
  auto normal = [](double v, double mu, double sigma) {
    return std::exp(-0.5 * (v - mu) * (v - mu) / (sigma * sigma)) / (sigma * std::sqrt(2 * M_PI));
  };
  const double p = a0 * normal(1.2, 1.5, std::exp(0.1)) + a1 * normal(1.2, 0.0, std::exp(-0.4));
  EXPECT_NEAR(mdn_nll<double>(L, out, base, y, nullptr), -std::log(p), 1e-12);
}

TEST(MotionGradients, WholeNetworkLoss) {
  std::mt19937_64 rng(7);
  const NetShape n = small_shape();
  const int B = 3;
  Vd theta = random_matrix(static_cast<int>(n.param_count()), 1, rng, 0.3);
  const Md x = random_matrix(n.input, n.window * B, rng);
  const Md y = random_matrix(n.input, B, rng);
  const Md mf = random_mask(n.hidden, B, rng, 0.4), mb = random_mask(n.hidden, B, rng, 0.4);
  Vd grad = Vd::Zero(theta.size());
  bilstm_mdn_loss(n, theta.data(), x, y, B, mf, mb, grad.data());
  auto loss = [&](const Vd& th) { return bilstm_mdn_loss<double>(n, th.data(), x, y, B, mf, mb, nullptr); };
  EXPECT_LE(max_relative_error(loss, theta, grad), 1e-5);
}

}  // namespace
}  // namespace startle::motion
