// Post-processing and DTW against independent computations.
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <random>

#include "models/motion/dtw.hpp"
#include "models/motion/post_process.hpp"

namespace startle::motion {
namespace {

Eigen::MatrixXd noisy_arm_motion(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  Eigen::MatrixXd m(12, n);
  for (int i = 0; i < n; ++i) {
    const double a = 0.05 * i;
    for (int arm = 0; arm < 2; ++arm) {
      const Eigen::Vector3d e(0.3 * std::sin(a), -0.3 * std::cos(a), 0.0);
      const Eigen::Vector3d w = e + Eigen::Vector3d(0.0, -0.25 * std::cos(2 * a), 0.25 * std::sin(2 * a));
      m.block<3, 1>(6 * arm, i) = e;
      m.block<3, 1>(6 * arm + 3, i) = w;
    }
    for (int r = 0; r < 12; ++r) m(r, i) += noise(rng);
  }
  return m;
}

TEST(MotionPostProcess, BoneLengthsBecomeConstant) {
  const Eigen::MatrixXd m = noisy_arm_motion(80, 1);
  const Eigen::MatrixXd out = post_process(m, 15, 50, PostProcessOptions{});
  const Eigen::Vector2d target = median_bone_lengths(m);
  EXPECT_NEAR(target(0), 0.30, 0.01);
  for (Eigen::Index i = 0; i < out.cols(); ++i)
    for (int arm = 0; arm < 2; ++arm) {
      const Eigen::Vector3d e = out.block<3, 1>(6 * arm, i), w = out.block<3, 1>(6 * arm + 3, i);
      EXPECT_NEAR(e.norm(), target(0), 1e-9);
      EXPECT_NEAR((w - e).norm(), target(1), 1e-9);
    }
  // 79 frames at 15 fps = 5.2667 s → 264 frames at 50 fps.
  EXPECT_EQ(out.cols(), 264);
}

TEST(MotionPostProcess, DenoiseHoldsStillRunsAtTheirMean) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(12, 12);
  for (int i = 0; i < 6; ++i) m(0, i) = 0.001 * (i % 2);  // jitter of 1 mm: still
  for (int i = 6; i < 12; ++i) m(0, i) = 0.05 * (i - 5);  // then a clear movement
  const Eigen::MatrixXd d = denoise_still_segments(m, 0.005, 4);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(d(0, i), 0.0005, 1e-12);
  for (int i = 6; i < 12; ++i) EXPECT_DOUBLE_EQ(d(0, i), m(0, i));
}

TEST(MotionPostProcess, SmootherKeepsConstantsAndReducesNoise) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Constant(12, 30, 0.7);
  EXPECT_NEAR((gaussian_smooth(c, 2.0) - c).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd x(12, 200);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = n(rng);
  const Eigen::MatrixXd s = gaussian_smooth(x, 2.0);
  EXPECT_LT(s.squaredNorm(), 0.3 * x.squaredNorm());
  // Direct evaluation of one interior output.
  double acc = 0, total = 0;
  for (int k = -6; k <= 6; ++k) {
    const double w = std::exp(-0.5 * k * k / 4.0);
    acc += w * x(3, 100 + k);
    total += w;
  }
  EXPECT_NEAR(s(3, 100), acc / total, 1e-12);
}

// Brute force over every monotone warping path (tiny inputs only).
double dtw_brute(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  std::function<double(int, int)> best = [&](int i, int j) -> double {
    const double d = (a.col(i) - b.col(j)).norm();
    if (i == 0 && j == 0) return d;
    double m = std::numeric_limits<double>::infinity();
    if (i > 0) m = std::min(m, best(i - 1, j));
    if (j > 0) m = std::min(m, best(i, j - 1));
    if (i > 0 && j > 0) m = std::min(m, best(i - 1, j - 1));
    return d + m;
  };
  return best(static_cast<int>(a.cols()) - 1, static_cast<int>(b.cols()) - 1) / double(a.cols() + b.cols());
}

TEST(MotionDtw, MatchesBruteForce) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::MatrixXd a(3, 4 + trial), b(3, 6 - trial / 2);
    for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = n(rng);
    for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = n(rng);
    EXPECT_NEAR(dtw_distance(a, b), dtw_brute(a, b), 1e-12);
  }
  Eigen::MatrixXd a(2, 5);
  a.setRandom();
  EXPECT_DOUBLE_EQ(dtw_distance(a, a), 0.0);
  EXPECT_THROW(dtw_distance(a, Eigen::MatrixXd(3, 2)), std::invalid_argument);
}

}  // namespace
}  // namespace startle::motion
