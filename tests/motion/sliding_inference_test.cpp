// The allocation-free sliding-window inference must give the same head output as the batched
// training forward pass on every window.
#include <gtest/gtest.h>

#include <random>

#include "models/motion/arm_features.hpp"
#include "models/motion/motion_network.hpp"

namespace startle::motion {
namespace {

TEST(MotionInference, SlidingWindowMatchesBatchedForward) {
  MotionNetwork net;
  net.shape.hidden = 7;
  net.shape.mixtures = 3;
  net.shape.window = 5;
  std::mt19937_64 rng(9);
  std::normal_distribution<float> n(0.0f, 0.4f);
  net.theta.resize(net.shape.param_count());
  for (auto& v : net.theta) v = n(rng);
  const int frames = 9;
  Eigen::MatrixXf seq(kFeatureCount, frames);
  for (Eigen::Index i = 0; i < seq.size(); ++i) seq.data()[i] = n(rng);
  SlidingBiLstm runner(net, frames);
  BiLstmMdnTrace<float> tr;
  for (int f = 0; f < frames; ++f) {
    runner.push_frame(seq.col(f));
    if (runner.frames() < net.shape.window) continue;
    const Mat<float> x = seq.middleCols(f + 1 - net.shape.window, net.shape.window);
    bilstm_mdn_forward(net.shape, net.theta.data(), x, 1, Mat<float>(), Mat<float>(), tr);
    EXPECT_LT((runner.head_output() - tr.out.col(0)).cwiseAbs().maxCoeff(), 1e-4f) << "window ending at " << f;
  }
}

}  // namespace
}  // namespace startle::motion
