// The mel-domain augmentations against direct hand computations.
#include "models/sound/train/augment.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace startle::sound::train;

namespace {
Eigen::MatrixXf ramp(int rows, int cols) {
  Eigen::MatrixXf m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = static_cast<float>(1 + r * 100 + c);
  return m;
}
}  // namespace

TEST(SoundAugment, ResampleFramesInterpolatesLinearly) {
  const auto p = ramp(3, 5);  // columns 1..5 (+100 r)
  const auto same = resample_frames(p, 5);
  EXPECT_TRUE(same.isApprox(p));
  const auto up = resample_frames(p, 9);  // every half step
  ASSERT_EQ(up.cols(), 9);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 9; ++c) EXPECT_NEAR(up(r, c), 1 + r * 100 + c * 0.5, 1e-4) << r << "," << c;
  const auto down = resample_frames(p, 3);  // columns 0, 2, 4
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(down(r, 0), p(r, 0), 1e-4);
    EXPECT_NEAR(down(r, 1), p(r, 2), 1e-4);
    EXPECT_NEAR(down(r, 2), p(r, 4), 1e-4);
  }
}

TEST(SoundAugment, ShiftBandsMovesRowsAndRepeatsEdges) {
  const auto p = ramp(6, 2);
  const auto up = shift_bands(p, 1.5);  // row b takes row b - 1.5
  EXPECT_NEAR(up(0, 0), p(0, 0), 1e-4);
  EXPECT_NEAR(up(1, 0), p(0, 0), 1e-4);              // clamped at the bottom edge
  EXPECT_NEAR(up(2, 1), 0.5f * (p(0, 1) + p(1, 1)), 1e-3);
  EXPECT_NEAR(up(5, 0), 0.5f * (p(3, 0) + p(4, 0)), 1e-3);
  const auto down = shift_bands(p, -2);
  EXPECT_NEAR(down(0, 0), p(2, 0), 1e-4);
  EXPECT_NEAR(down(5, 1), p(5, 1), 1e-4);            // clamped at the top edge
  EXPECT_TRUE(shift_bands(p, 0).isApprox(p));
}

TEST(SoundAugment, BandLimitRemovesOnlyBandsAboveTheCutoff) {
  startle::audio::MelConfig mel;
  Eigen::MatrixXf p = Eigen::MatrixXf::Ones(mel.n_mels, 4);
  AugmentOptions o;
  o.bandlimit_probability = 1;
  o.bandlimit_min_hz = 5000;
  std::mt19937 rng(3);
  band_limit(p, mel, o, rng);
  // Centres from the mel formula directly; the cutoff is somewhere in [5000, fmax], so every band
  // centred below 5 kHz is kept and every removed band lies above every kept one.
  const double lo = 2595 * std::log10(1 + mel.fmin / 700.0), hi = 2595 * std::log10(1 + mel.fmax / 700.0);
  bool removed_seen = false;
  for (int b = 0; b < mel.n_mels; ++b) {
    const double centre = 700 * (std::pow(10.0, (lo + (b + 1) * (hi - lo) / (mel.n_mels + 1)) / 2595) - 1);
    const bool removed = p(b, 0) < 1e-3f;
    if (centre < 5000) {
      EXPECT_FALSE(removed) << b;
    }
    if (removed_seen) {
      EXPECT_TRUE(removed) << b;
    }
    removed_seen = removed_seen || removed;
    if (removed) {
      EXPECT_NEAR(p(b, 2), 1e-6f, 1e-9f);
    }
  }
  Eigen::MatrixXf q = Eigen::MatrixXf::Ones(mel.n_mels, 4);
  o.bandlimit_probability = 0;
  band_limit(q, mel, o, rng);
  EXPECT_EQ(q.minCoeff(), 1.0f);
}

TEST(SoundAugment, StretchedCropLengthsStayInRange) {
  AugmentOptions o;
  o.stretch_probability = 1;
  o.stretch_max = 0.2;
  std::mt19937 rng(5);
  int shorter = 0, longer = 0;
  for (int i = 0; i < 200; ++i) {
    const int n = stretched_crop_frames(100, o, rng);
    EXPECT_GE(n, 83);
    EXPECT_LE(n, 120);
    shorter += n < 100;
    longer += n > 100;
  }
  EXPECT_GT(shorter, 20);
  EXPECT_GT(longer, 20);
  o.stretch_probability = 0;
  EXPECT_EQ(stretched_crop_frames(100, o, rng), 100);
}
