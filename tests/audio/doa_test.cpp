#include "core/audio/doa.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/audio/gcc_phat.hpp"
#include "core/audio/mic_array_simulator.hpp"

using namespace startle::audio;

namespace {

std::vector<float> white(std::size_t n, unsigned seed, float sd = 0.2f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0.0f, sd);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// A burst of noise after silence: a sharp onset at `onset`.
std::vector<float> burst(std::size_t n, std::size_t onset, unsigned seed) {
  auto v = white(n, seed);
  for (std::size_t i = 0; i < onset; ++i) v[i] = 0.0f;
  return v;
}

// Band-limited fractional delay by an independent method: the exact DFT phase shift.
std::vector<float> delayed_by_dft(const std::vector<float>& x, double delay) {
  const std::size_t n = x.size();
  std::vector<double> out(n, 0.0);
  for (std::size_t k = 0; k <= n / 2; ++k) {
    std::complex<double> Xk = 0;
    for (std::size_t i = 0; i < n; ++i) Xk += double(x[i]) * std::polar(1.0, -2 * std::numbers::pi * k * i / n);
    const double w = (k == 0 || 2 * k == n) ? 1.0 : 2.0;
    for (std::size_t i = 0; i < n; ++i)
      out[i] += w / n * (Xk * std::polar(1.0, 2 * std::numbers::pi * k * (i - delay) / n)).real();
  }
  return std::vector<float>(out.begin(), out.end());
}

}  // namespace

TEST(MicArray, NaoGeometry) {
  const MicArray m = MicArray::nao_default();
  EXPECT_DOUBLE_EQ(m.positions[kMicFront].x(), 0.0489);
  EXPECT_DOUBLE_EQ(m.positions[kMicLeft].y(), 0.0606);
  EXPECT_DOUBLE_EQ(m.positions[kMicRight].y(), -0.0606);
  EXPECT_NEAR(m.aperture(), 2 * 0.0606, 1e-3);
  EXPECT_NEAR(direction_vector(90, 0).y(), 1.0, 1e-12);  // positive azimuth = left
  EXPECT_NEAR(direction_vector(0, 90).z(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(wrap_azimuth_deg(270), -90);
  EXPECT_DOUBLE_EQ(wrap_azimuth_deg(-180), 180);
  EXPECT_DOUBLE_EQ(azimuth_error_deg(170, -170), 20);
}

TEST(GccPhat, IntegerAndFractionalDelay) {
  const auto a = white(2048, 1);
  for (int d : {0, 3, -5}) {
    std::vector<float> b(a.size(), 0.0f);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const long j = static_cast<long>(i) - d;
      if (j >= 0 && j < static_cast<long>(a.size())) b[i] = a[static_cast<std::size_t>(j)];
    }
    const GccResult r = gcc_phat(a, b, 16000, 0.001);
    EXPECT_NEAR(r.delay_s * 16000, d, 0.02) << d;
    EXPECT_GT(r.peak, 0.9);
  }
  const auto a2 = white(512, 2);
  for (double d : {1.25, -2.6, 0.4}) {
    const auto b = delayed_by_dft(a2, d);
    const GccResult r = gcc_phat(a2, b, 16000, 0.0005, 32);
    EXPECT_NEAR(r.delay_s * 16000, d, 0.08) << d;
  }
}

TEST(GccPhat, BadInputs) {
  EXPECT_THROW(gcc_phat({}, {}, 16000, 0.001), AudioError);
  EXPECT_THROW(gcc_phat({1, 2}, {1}, 16000, 0.001), AudioError);
  EXPECT_THROW(gcc_phat({1, 2}, {1, 2}, 0, 0.001), AudioError);
  EXPECT_THROW(gcc_phat({1, 2}, {1, 2}, 16000, 0.001, 3), AudioError);
  EXPECT_THROW(gcc_phat({1, 2}, {1, 2}, 16000, -1), AudioError);
  // Silence: defined result, no NaN.
  const GccResult r = gcc_phat(std::vector<float>(64, 0.0f), std::vector<float>(64, 0.0f), 16000, 0.001);
  EXPECT_TRUE(std::isfinite(r.delay_s));
}

TEST(Simulator, DelaysMatchGeometry) {
  const MicArray m = MicArray::nao_default();
  const auto x = burst(4000, 1000, 5);
  RenderOptions o;
  o.azimuth_deg = 50;
  o.elevation_deg = 10;
  o.distance_m = 1.5;
  const AudioClip c = render_from_direction(x, 16000, m, o);
  ASSERT_EQ(c.channel_count(), 4u);
  ASSERT_EQ(c.frames(), x.size());
  const Eigen::Vector3d src = 1.5 * direction_vector(50, 10);
  const auto d = arrival_delays_s(m, src);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(d[i], (src - m.positions[i]).norm() / kSpeedOfSound, 1e-15);
    // Each channel is the input delayed by (d_i − distance/c): check with GCC against the input.
    const GccResult g = gcc_phat(x, c.channels[i], 16000, 0.001, 32);
    EXPECT_NEAR(g.delay_s, d[i] - 1.5 / kSpeedOfSound, 2e-6) << "mic " << i;
  }
  // Level: 1/r relative to the origin (a low tone, so the interpolator's response is flat).
  std::vector<float> tone(4000);
  for (std::size_t i = 0; i < tone.size(); ++i) tone[i] = 0.3f * static_cast<float>(std::sin(2 * std::numbers::pi * 500 * i / 16000.0));
  const AudioClip t = render_from_direction(tone, 16000, m, o);
  auto mid = [](const std::vector<float>& v) { return std::vector<float>(v.begin() + 500, v.end() - 500); };
  const double e0 = rms_dbfs(mid(t.channels[kMicLeft])), e1 = rms_dbfs(mid(t.channels[kMicRight]));
  EXPECT_NEAR(e0 - e1, 20 * std::log10((src - m.positions[kMicRight]).norm() / (src - m.positions[kMicLeft]).norm()), 0.02);
  EXPECT_NEAR(e0, rms_dbfs(mid(tone)) + 20 * std::log10(1.5 / (src - m.positions[kMicLeft]).norm()), 0.02);
  RenderOptions k = o;
  k.keep_propagation_delay = true;
  const AudioClip cd = render_from_direction(x, 16000, m, k);
  EXPECT_NEAR(gcc_phat(x, cd.channels[0], 16000, 0.006, 8).delay_s, d[0], 3e-6);
}

TEST(Simulator, ReverbAndNoise) {
  const MicArray m = MicArray::nao_default();
  const auto x = burst(16000, 2000, 6);
  RenderOptions o;
  o.azimuth_deg = -120;
  o.rt60_s = 0.4;
  o.snr_db = 10;
  o.seed = 3;
  const AudioClip c = render_from_direction(x, 16000, m, o);
  ASSERT_EQ(c.frames(), x.size());
  // Noise before the onset is ~10 dB below the active signal (reverb adds energy too).
  std::vector<float> pre(c.channels[0].begin(), c.channels[0].begin() + 1900);
  std::vector<float> post(c.channels[0].begin() + 4000, c.channels[0].end());
  EXPECT_NEAR(rms_dbfs(post) - rms_dbfs(pre), 10.0, 3.0);
  // Reverberation tail: energy after the burst ends decays over the RT60, not instantly.
  auto y = x;
  std::fill(y.begin() + 6000, y.end(), 0.0f);
  o.snr_db = std::numeric_limits<double>::infinity();
  const AudioClip r = render_from_direction(y, 16000, m, o);
  std::vector<float> tail1(r.channels[0].begin() + 6400, r.channels[0].begin() + 7200);
  std::vector<float> tail2(r.channels[0].begin() + 8000, r.channels[0].begin() + 8800);
  std::vector<float> body(r.channels[0].begin() + 4000, r.channels[0].begin() + 6000);
  const double drop_per_s = (rms_dbfs(tail1) - rms_dbfs(tail2)) / 0.1;  // dB/s
  EXPECT_NEAR(60.0 / drop_per_s, 0.4, 0.2);  // roughly the requested RT60
  EXPECT_LT(rms_dbfs(tail1), rms_dbfs(body));
  // Fixed seed: reproducible.
  o.snr_db = 10;
  EXPECT_EQ(render_from_direction(x, 16000, m, o).channels, c.channels);
  // Absolute noise level.
  RenderOptions q;
  q.noise_dbfs = -50;
  const AudioClip z = render_from_direction(std::vector<float>(8000, 0.0f), 16000, m, q);
  EXPECT_NEAR(rms_dbfs(z.channels[2]), -50, 0.5);
  const auto noise = generate_fan_noise(3000, 16000, 1);
  q.noise = &noise;
  EXPECT_NEAR(rms_dbfs(render_from_direction(std::vector<float>(8000, 0.0f), 16000, m, q).channels[1]), -50, 0.5);
}

TEST(Simulator, BadInputs) {
  const MicArray m = MicArray::nao_default();
  RenderOptions o;
  EXPECT_THROW(render_from_direction({}, 16000, m, o), AudioError);
  EXPECT_THROW(render_from_direction({0.1f, std::nanf("")}, 16000, m, o), AudioError);
  EXPECT_THROW(render_from_direction({0.1f}, 0, m, o), AudioError);
  o.distance_m = 0;
  EXPECT_THROW(render_from_direction({0.1f}, 16000, m, o), AudioError);
  o = {};
  o.rt60_s = -1;
  EXPECT_THROW(render_from_direction({0.1f}, 16000, m, o), AudioError);
  o = {};
  o.rt60_s = 0.3;
  o.distance_m = 10;  // outside the default 7×6×3 m room
  EXPECT_THROW(render_from_direction({0.1f}, 16000, m, o), AudioError);
  o = {};
  std::vector<float> tiny{0.1f};
  o.noise = &tiny;
  o.snr_db = 0;
  EXPECT_THROW(render_from_direction({0.1f}, 16000, m, o), AudioError);
}

TEST(Doa, AnechoicDirections) {
  const MicArray m = MicArray::nao_default();
  const auto x = burst(8000, 3200, 9);
  const Doa doa(m, 16000);
  for (double az : {0.0, 35.0, 90.0, 150.0, -60.0, -170.0, -95.0}) {
    RenderOptions o;
    o.azimuth_deg = az;
    o.snr_db = 30;
    o.seed = static_cast<std::uint64_t>(az + 400);
    const DoaResult r = doa.estimate(render_from_direction(x, 16000, m, o), 3200);
    EXPECT_LT(azimuth_error_deg(r.azimuth_deg, az), 3.0) << az << " got " << r.azimuth_deg;
    EXPECT_GT(r.confidence, 0.3);
  }
}

TEST(Doa, ReverberantDirection) {
  const MicArray m = MicArray::nao_default();
  const auto x = burst(8000, 3200, 10);
  const Doa doa(m, 16000);
  RenderOptions o;
  o.azimuth_deg = 60;
  o.rt60_s = 0.4;
  o.snr_db = 10;
  const DoaResult r = doa.estimate(render_from_direction(x, 16000, m, o), 3200);
  EXPECT_LT(azimuth_error_deg(r.azimuth_deg, 60), 15.0) << r.azimuth_deg;
}

TEST(Doa, BadInputs) {
  const MicArray m = MicArray::nao_default();
  const Doa doa(m, 16000);
  AudioClip two;
  two.channels.assign(2, std::vector<float>(1000, 0.0f));
  EXPECT_THROW(doa.estimate(two, 10), AudioError);
  AudioClip four;
  four.channels.assign(4, std::vector<float>(1000, 0.0f));
  four.sample_rate = 48000;
  EXPECT_THROW(doa.estimate(four, 10), AudioError);
  four.sample_rate = 16000;
  EXPECT_THROW(doa.estimate(four, 5000), AudioError);  // onset beyond the clip
  EXPECT_NO_THROW(doa.estimate(four, 100));            // silence: some answer, no crash
  DoaConfig bad;
  bad.frame = 500;
  EXPECT_THROW(Doa(m, 16000, bad), AudioError);
  bad = {};
  bad.elevations_deg.clear();
  EXPECT_THROW(Doa(m, 16000, bad), AudioError);
  EXPECT_THROW(Doa(m, 0), AudioError);
}
