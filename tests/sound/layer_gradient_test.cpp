// Every trainable layer's backward pass against central finite differences, in double precision.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "models/sound/train/activation_layers.hpp"
#include "models/sound/train/batch_norm_layer.hpp"
#include "models/sound/train/conv_layer.hpp"
#include "models/sound/train/dense_layer.hpp"
#include "models/sound/train/pool_layers.hpp"
#include "models/sound/train/softmax_loss.hpp"
#include "models/sound/train/train_network.hpp"

using namespace startle::sound::train;
using Mat = RowMatrixT<double>;

namespace {

constexpr double kStep = 1e-6;

Tensor4<double> random_tensor(int n, int c, int h, int w, std::mt19937& rng) {
  Tensor4<double> t(n, c, h, w);
  std::normal_distribution<double> nd;
  for (auto& v : t.v) v = nd(rng);
  return t;
}

// Checks d(loss)/d(values) (given as `analytic`) against central differences of `loss`.
void expect_gradient(std::vector<double>& values, const std::vector<double>& analytic, const std::function<double()>& loss, const std::string& what) {
  ASSERT_EQ(values.size(), analytic.size()) << what;
  double max_err = 0;
  for (std::size_t k = 0; k < values.size(); ++k) {
    const double keep = values[k];
    values[k] = keep + kStep;
    const double up = loss();
    values[k] = keep - kStep;
    const double down = loss();
    values[k] = keep;
    const double numeric = (up - down) / (2 * kStep);
    const double err = std::abs(numeric - analytic[k]) / std::max(1.0, std::abs(numeric));
    max_err = std::max(max_err, err);
    EXPECT_NEAR(analytic[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << what << " element " << k;
  }
  EXPECT_LT(max_err, 1e-5) << what;
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t k = 0; k < a.size(); ++k) s += a[k] * b[k];
  return s;
}

}  // namespace

TEST(SoundLayerGradient, Conv) {
  std::mt19937 rng(1);
  ConvLayer<double> conv(2, 3, rng);
  auto x = random_tensor(2, 2, 5, 4, rng);
  auto r = random_tensor(2, 3, 5, 4, rng);
  auto loss = [&] { return dot(conv.forward(x).v, r.v); };
  conv.forward(x);
  std::vector<ParamRef<double>> ps;
  conv.params(ps, "c");
  for (auto& p : ps) std::fill(p.grad->begin(), p.grad->end(), 0.0);
  auto dx = conv.backward(r);
  expect_gradient(x.v, dx.v, loss, "conv input");
  for (auto& p : ps) expect_gradient(*p.value, *p.grad, loss, p.name);
}

TEST(SoundLayerGradient, BatchNormTrainingAndEval) {
  std::mt19937 rng(2);
  for (bool training : {true, false}) {
    BatchNormLayer<double> bn(3);
    bn.running_mean() = {0.3, -0.2, 0.1};
    bn.running_var() = {1.5, 0.7, 2.0};
    std::vector<ParamRef<double>> ps;
    bn.params(ps, "bn");
    std::normal_distribution<double> nd;
    for (auto& p : ps)
      for (auto& v : *p.value) v += 0.5 * nd(rng);
    auto x = random_tensor(3, 3, 2, 3, rng);
    auto r = random_tensor(3, 3, 2, 3, rng);
    const auto mean0 = bn.running_mean();
    const auto var0 = bn.running_var();
    auto loss = [&] {
      bn.running_mean() = mean0;
      bn.running_var() = var0;
      return dot(bn.forward(x, training).v, r.v);
    };
    loss();
    for (auto& p : ps) std::fill(p.grad->begin(), p.grad->end(), 0.0);
    auto dx = bn.backward(r);
    expect_gradient(x.v, dx.v, loss, training ? "bn input (training)" : "bn input (eval)");
    for (auto& p : ps) expect_gradient(*p.value, *p.grad, loss, p.name);
  }
}

TEST(SoundLayerGradient, ReluAndMaxPool) {
  std::mt19937 rng(3);
  ReluLayer<double> relu;
  MaxPool2Layer<double> pool;
  auto x = random_tensor(2, 2, 5, 6, rng);  // odd height: the last row is dropped by the floor
  auto r = random_tensor(2, 2, 2, 3, rng);
  auto loss = [&] { return dot(pool.forward(relu.forward(x)).v, r.v); };
  loss();
  auto dx = relu.backward(pool.backward(r));
  expect_gradient(x.v, dx.v, loss, "relu+maxpool input");
}

TEST(SoundLayerGradient, GlobalPoolDenseLeakyDropoutLoss) {
  std::mt19937 rng(4);
  GlobalPoolLayer<double> gp;
  DenseLayer<double> dense(6, 4, rng);
  LeakyReluLayer<double> leaky(0.1);
  DropoutLayer<double> dropout(0.0);
  auto x = random_tensor(3, 3, 2, 4, rng);
  Mat targets = Mat::Zero(3, 4);
  targets(0, 1) = 1;
  targets(1, 3) = 1;
  targets.row(2).setConstant(0.25);  // a uniform (background) target
  std::vector<double> weights{1.0, 2.0, 0.5};
  Mat dlogits;
  auto loss = [&] {
    Mat d;
    return softmax_cross_entropy<double>(leaky.forward(dense.forward(dropout.forward(gp.forward(x), true, rng))), targets, weights, d);
  };
  const Mat out = leaky.forward(dense.forward(dropout.forward(gp.forward(x), true, rng)));
  softmax_cross_entropy<double>(out, targets, weights, dlogits);
  std::vector<ParamRef<double>> ps;
  dense.params(ps, "dense");
  for (auto& p : ps) std::fill(p.grad->begin(), p.grad->end(), 0.0);
  auto dx = gp.backward(dropout.backward(dense.backward(leaky.backward(dlogits))));
  expect_gradient(x.v, dx.v, loss, "gpool+dense+leaky+loss input");
  for (auto& p : ps) expect_gradient(*p.value, *p.grad, loss, p.name);
}

TEST(SoundLayerGradient, DropoutScalesKeptUnits) {
  std::mt19937 rng(5);
  DropoutLayer<double> dropout(0.5);
  Mat x = Mat::Ones(20, 50);
  Mat y = dropout.forward(x, true, rng);
  int kept = 0;
  for (Eigen::Index k = 0; k < y.size(); ++k) {
    ASSERT_TRUE(y.data()[k] == 0.0 || y.data()[k] == 2.0);
    kept += y.data()[k] > 0;
  }
  EXPECT_GT(kept, 350);
  EXPECT_LT(kept, 650);
  EXPECT_EQ(dropout.forward(x, false, rng), x);
}

TEST(SoundLayerGradient, WholeNetwork) {
  startle::sound::nn::CnnArch arch;
  arch.n_mels = 8;
  arch.frames = 6;
  arch.channels = {2, 3};
  arch.dense_units = 5;
  arch.n_classes = 3;
  TrainNetwork<double> net(arch, 0.0, 7);
  std::mt19937 rng(8);
  auto x = random_tensor(2, 1, 8, 6, rng);
  Mat targets = Mat::Zero(2, 3);
  targets(0, 2) = 1;
  targets(1, 0) = 1;
  std::vector<double> weights{1.0, 1.0};
  auto params = net.params();
  auto state = net.state();
  std::vector<std::vector<double>> saved;
  for (auto* s : state) saved.push_back(*s);
  auto loss = [&] {
    for (std::size_t i = params.size(); i < state.size(); ++i) *state[i] = saved[i];  // running stats only
    Mat d;
    return softmax_cross_entropy<double>(net.forward(x, true), targets, weights, d);
  };
  Mat dlogits;
  softmax_cross_entropy<double>(net.forward(x, true), targets, weights, dlogits);
  net.zero_grad();
  net.backward(dlogits);
  for (auto& p : params) expect_gradient(*p.value, *p.grad, loss, "network " + p.name);
}

TEST(SoundNetwork, FoldedInferenceMatchesEvalModeTraining) {
  startle::sound::nn::CnnArch arch;
  arch.n_mels = 16;
  arch.frames = 20;
  arch.channels = {4, 6, 8};
  arch.dense_units = 7;
  arch.n_classes = 4;
  TrainNetwork<float> net(arch, 0.3, 11);
  std::mt19937 rng(12);
  std::normal_distribution<float> nd;
  // A few training steps' worth of batch statistics so the running mean/var are not trivial.
  for (int it = 0; it < 5; ++it) {
    Tensor4<float> x(4, 1, 16, 20);
    for (auto& v : x.v) v = 2.0f * nd(rng) + 1.0f;
    net.forward(x, true);
  }
  Tensor4<float> x(3, 1, 16, 20);
  for (auto& v : x.v) v = nd(rng);
  const auto expected = net.forward(x, false);
  startle::sound::nn::CnnModel model(net.to_inference());
  for (int i = 0; i < 3; ++i) {
    auto got = model.logits(x.sample(i));
    ASSERT_EQ(got.size(), 4u);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], expected(i, c), 1e-4f * std::max(1.0f, std::abs(expected(i, c))));
  }
}
