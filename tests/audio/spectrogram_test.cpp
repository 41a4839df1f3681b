#include "core/audio/spectrogram.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "core/audio/audio_error.hpp"
#include "core/audio/real_fft.hpp"

using namespace startle::audio;

namespace {

std::vector<float> noise(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0.0f, 0.3f);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// The textbook O(N²) DFT of one windowed frame, in double precision, written independently of
// the FFT path: the frame is taken straight from the signal with the centring rule.
std::vector<std::complex<double>> direct_frame_dft(const std::vector<float>& s, const StftConfig& c, long t) {
  const long n_fft = c.n_fft, win = c.win_length;
  const long start = t * c.hop - (c.center ? n_fft / 2 : 0);
  std::vector<double> frame(static_cast<std::size_t>(n_fft), 0.0);
  for (long n = 0; n < n_fft; ++n) {
    const long k = n - (n_fft - win) / 2;  // index into the window
    const long idx = start + n;
    if (k < 0 || k >= win || idx < 0 || idx >= static_cast<long>(s.size())) continue;
    const double w = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * k / win);
    frame[static_cast<std::size_t>(n)] = s[static_cast<std::size_t>(idx)] * w;
  }
  std::vector<std::complex<double>> out(static_cast<std::size_t>(n_fft / 2 + 1));
  for (long b = 0; b <= n_fft / 2; ++b) {
    std::complex<double> acc = 0;
    for (long n = 0; n < n_fft; ++n) acc += frame[static_cast<std::size_t>(n)] * std::polar(1.0, -2 * std::numbers::pi * b * n / n_fft);
    out[static_cast<std::size_t>(b)] = acc;
  }
  return out;
}

}  // namespace

TEST(RealFft, MatchesDirectDftAndInverts) {
  for (std::size_t n : {8u, 15u, 64u, 100u}) {
    RealFft fft(n);
    auto x = noise(n, static_cast<unsigned>(n));
    std::vector<std::complex<float>> X(fft.bins());
    fft.forward(x.data(), X.data());
    for (std::size_t k = 0; k < fft.bins(); ++k) {
      std::complex<double> acc = 0;
      for (std::size_t i = 0; i < n; ++i) acc += double(x[i]) * std::polar(1.0, -2 * std::numbers::pi * k * i / n);
      EXPECT_NEAR(X[k].real(), acc.real(), 1e-4) << n << " " << k;
      EXPECT_NEAR(X[k].imag(), acc.imag(), 1e-4) << n << " " << k;
    }
    std::vector<float> back(n);
    fft.inverse(X.data(), back.data());
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(back[i], x[i], 1e-5);
  }
  EXPECT_THROW(RealFft(0), AudioError);
  EXPECT_THROW(RealFft(1), AudioError);
}

TEST(Spectrogram, StftMatchesDirectDft) {
  const auto s = noise(3000, 7);
  for (bool center : {true, false}) {
    StftConfig c;
    c.n_fft = 256;
    c.win_length = 200;
    c.hop = 100;
    c.center = center;
    const Eigen::MatrixXcf X = stft(s, c);
    ASSERT_EQ(X.rows(), 129);
    ASSERT_EQ(X.cols(), center ? 1 + 3000 / 100 : 1 + (3000 - 256) / 100);
    for (long t : {0L, 1L, static_cast<long>(X.cols()) / 2, static_cast<long>(X.cols()) - 1}) {
      const auto ref = direct_frame_dft(s, c, t);
      for (int b = 0; b < X.rows(); ++b) {
        EXPECT_NEAR(X(b, t).real(), ref[static_cast<std::size_t>(b)].real(), 2e-4) << "frame " << t << " bin " << b;
        EXPECT_NEAR(X(b, t).imag(), ref[static_cast<std::size_t>(b)].imag(), 2e-4) << "frame " << t << " bin " << b;
      }
    }
  }
}

TEST(Spectrogram, PowerAndDb) {
  const auto s = noise(1600, 2);
  StftConfig c;
  const Eigen::MatrixXcf X = stft(s, c);
  const Eigen::MatrixXf P = power_spectrogram(s, c);
  EXPECT_NEAR(P(10, 3), std::norm(X(10, 3)), 1e-3);
  const Eigen::MatrixXf db = log_spectrogram(s, c, 50.0f);
  EXPECT_NEAR(db(10, 3), std::max(10 * std::log10(P(10, 3)), 10 * std::log10(P.maxCoeff()) - 50), 1e-3);
  EXPECT_LE(db.maxCoeff() - db.minCoeff(), 50.0f + 1e-3f);
  EXPECT_GE(db.minCoeff(), 10 * std::log10(P.maxCoeff()) - 50 - 1e-3f);
  Eigen::MatrixXf p(1, 2);
  p << 1.0f, 0.0f;
  const Eigen::MatrixXf d = power_to_db(p, 0.1f, 0.0f);
  EXPECT_NEAR(d(0, 0), 10.0f, 1e-5);
  EXPECT_EQ(d(0, 1), -200.0f);
  EXPECT_THROW(power_to_db(p, 0.0f), AudioError);
}

TEST(Spectrogram, MelFilterbankShape) {
  MelConfig c;
  const Eigen::MatrixXf fb = mel_filterbank(c);
  ASSERT_EQ(fb.rows(), 64);
  ASSERT_EQ(fb.cols(), 257);
  EXPECT_NEAR(mel_to_hz(hz_to_mel(1234.5)), 1234.5, 1e-9);
  EXPECT_NEAR(hz_to_mel(1000), 1000, 0.1);  // the HTK scale's anchor
  for (int m = 0; m < fb.rows(); ++m) {
    EXPECT_GT(fb.row(m).sum(), 0.0f) << "empty mel band " << m;
    EXPECT_LE(fb.row(m).maxCoeff(), 1.0f + 1e-6f);
    // The peak bin is the one nearest the band centre from the mel formula.
    const double centre = mel_to_hz(hz_to_mel(c.fmin) + (hz_to_mel(c.fmax) - hz_to_mel(c.fmin)) * (m + 1) / (c.n_mels + 1));
    Eigen::Index arg;
    fb.row(m).maxCoeff(&arg);
    EXPECT_NEAR(static_cast<double>(arg) * c.sample_rate / c.n_fft, centre, c.sample_rate / double(c.n_fft)) << m;
  }
  // Nothing outside [fmin, fmax].
  EXPECT_EQ(fb.col(0).sum(), 0.0f);
}

TEST(Spectrogram, LogMelOfToneAndShape) {
  MelConfig c;
  std::vector<float> tone(16000);
  for (std::size_t i = 0; i < tone.size(); ++i) tone[i] = 0.5f * static_cast<float>(std::sin(2 * std::numbers::pi * 2000.0 * i / 16000));
  const Eigen::MatrixXf m = log_mel_spectrogram(tone, c);
  ASSERT_EQ(m.rows(), 64);
  ASSERT_EQ(m.cols(), 1 + 16000 / 160);
  Eigen::Index arg;
  m.col(50).maxCoeff(&arg);
  const double centre = mel_to_hz(hz_to_mel(c.fmin) + (hz_to_mel(c.fmax) - hz_to_mel(c.fmin)) * (arg + 1) / (c.n_mels + 1));
  EXPECT_NEAR(centre, 2000.0, 150.0);
  EXPECT_NEAR(m.maxCoeff() - m.minCoeff(), 80.0f, 1e-3);
  // Equals filterbank × |direct DFT|² for one frame.
  const auto ref = direct_frame_dft(tone, StftConfig{}, 50);
  Eigen::VectorXf pw(257);
  for (int b = 0; b < 257; ++b) pw(b) = static_cast<float>(std::norm(ref[static_cast<std::size_t>(b)]));
  const Eigen::VectorXf mel = mel_filterbank(c) * pw;
  EXPECT_NEAR(m(arg, 50), 10 * std::log10(mel(arg)), 0.01);
}

TEST(Spectrogram, BadInputs) {
  MelConfig c;
  EXPECT_THROW(log_mel_spectrogram({}, c), AudioError);
  std::vector<float> nan_signal(1000, 0.0f);
  nan_signal[5] = std::nanf("");
  EXPECT_THROW(log_mel_spectrogram(nan_signal, c), AudioError);
  std::vector<float> s(1000, 0.1f);
  MelConfig bad = c;
  bad.fmax = 9000;
  EXPECT_THROW(log_mel_spectrogram(s, bad), AudioError);
  bad = c;
  bad.n_mels = 0;
  EXPECT_THROW(log_mel_spectrogram(s, bad), AudioError);
  bad = c;
  bad.win_length = 1024;
  EXPECT_THROW(log_mel_spectrogram(s, bad), AudioError);
  bad = c;
  bad.hop = 0;
  EXPECT_THROW(log_mel_spectrogram(s, bad), AudioError);
  StftConfig sc;
  sc.center = false;
  EXPECT_THROW(stft(std::vector<float>(100, 0.0f), sc), AudioError);
  // A very short signal still gives one frame with centring.
  EXPECT_EQ(log_mel_spectrogram(std::vector<float>(10, 0.1f), c).cols(), 1);
  // Silence: all values equal, no NaN.
  const Eigen::MatrixXf z = log_mel_spectrogram(std::vector<float>(800, 0.0f), c);
  EXPECT_TRUE(z.allFinite());
}
