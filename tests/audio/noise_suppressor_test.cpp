// The streaming noise suppressor against a slow reference (a direct DFT of the same algorithm),
// exact reconstruction where it does not suppress, the microphones' time differences kept, fan
// noise removed with a tone kept, and the watcher still timing onsets sample-accurately with it on.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "core/audio/audio_error.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/noise_suppressor.hpp"
#include "core/audio/sound_watcher.hpp"

using namespace startle::audio;

namespace {

AudioClip white(std::size_t channels, std::size_t frames, float rms, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, rms);
  AudioClip c;
  c.sample_rate = 16000;
  c.channels.assign(channels, std::vector<float>(frames));
  for (auto& ch : c.channels)
    for (auto& v : ch) v = g(rng);
  return c;
}

AudioClip run(NoiseSuppressor& s, const AudioClip& in, std::size_t block) {
  AudioClip out;
  out.sample_rate = in.sample_rate;
  out.channels.assign(in.channel_count(), {});
  for (std::size_t at = 0; at < in.frames(); at += block) {
    AudioClip b;
    b.sample_rate = in.sample_rate;
    for (const auto& ch : in.channels)
      b.channels.emplace_back(ch.begin() + static_cast<long>(at), ch.begin() + static_cast<long>(std::min(in.frames(), at + block)));
    const AudioClip o = s.push(b);
    for (std::size_t c = 0; c < o.channel_count(); ++c) out.channels[c].insert(out.channels[c].end(), o.channels[c].begin(), o.channels[c].end());
  }
  return out;
}

// The same algorithm written directly: every frame's DFT by its definition, the noise rule and
// the gain as documented, overlap-add by the window. O(n^2) per frame: short signals only.
AudioClip slow_reference(const AudioClip& in, const SuppressorConfig& c) {
  const std::size_t n = static_cast<std::size_t>(c.n_fft), hop = n / 2, bins = n / 2 + 1, chans = in.channel_count();
  const double rise = std::pow(10.0, c.noise_rise_db_per_s * static_cast<double>(hop) / in.sample_rate / 10.0);
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) w[i] = std::sin(std::numbers::pi * static_cast<double>(i) / static_cast<double>(n));
  // Padded with a half-frame of zeros in front, as the stream starts.
  std::vector<std::vector<double>> x(chans), y(chans);
  for (std::size_t ch = 0; ch < chans; ++ch) {
    x[ch].assign(hop, 0.0);
    x[ch].insert(x[ch].end(), in.channels[ch].begin(), in.channels[ch].end());
    y[ch].assign(x[ch].size() + n, 0.0);
  }
  std::vector<double> smoothed(bins), noise(bins), gain(bins, 1.0);
  std::size_t frame = 0;
  for (std::size_t s = 0; s + n <= x[0].size(); s += hop, ++frame) {
    std::vector<std::vector<std::complex<double>>> X(chans, std::vector<std::complex<double>>(bins));
    std::vector<double> p(bins, 0.0);
    for (std::size_t ch = 0; ch < chans; ++ch)
      for (std::size_t k = 0; k < bins; ++k) {
        std::complex<double> acc = 0;
        for (std::size_t i = 0; i < n; ++i)
          acc += x[ch][s + i] * w[i] * std::polar(1.0, -2 * std::numbers::pi * static_cast<double>(k * i) / static_cast<double>(n));
        X[ch][k] = acc;
        p[k] += std::norm(acc) / static_cast<double>(chans);
      }
    for (std::size_t k = 0; k < bins; ++k) {
      smoothed[k] = frame == 0 ? p[k] : c.power_smoothing * smoothed[k] + (1 - c.power_smoothing) * p[k];
      noise[k] = frame == 0 ? smoothed[k] : std::min(smoothed[k], noise[k] * rise);
      const double g = p[k] > 0 ? std::max(c.gain_floor, 1 - c.oversubtraction * noise[k] / p[k]) : c.gain_floor;
      gain[k] = c.smoothing * gain[k] + (1 - c.smoothing) * g;
    }
    for (std::size_t ch = 0; ch < chans; ++ch)
      for (std::size_t i = 0; i < n; ++i) {
        // Inverse real DFT from the half spectrum (conjugate symmetry).
        double v = 0;
        for (std::size_t k = 0; k < bins; ++k) {
          const double weight = (k == 0 || k == n / 2) ? 1.0 : 2.0;
          v += weight * (X[ch][k] * gain[k] * std::polar(1.0, 2 * std::numbers::pi * static_cast<double>(k * i) / static_cast<double>(n))).real();
        }
        y[ch][s + i] += v / static_cast<double>(n) * w[i];
      }
  }
  AudioClip out;
  out.sample_rate = in.sample_rate;
  const std::size_t final_samples = frame >= 1 ? (frame - 1) * hop : 0;  // those two frames cover
  for (std::size_t ch = 0; ch < chans; ++ch)
    out.channels.emplace_back(y[ch].begin() + static_cast<long>(hop), y[ch].begin() + static_cast<long>(hop + final_samples));
  return out;
}

double power(const std::vector<float>& x, std::size_t from, std::size_t to) {
  double p = 0;
  for (std::size_t i = from; i < to; ++i) p += double(x[i]) * x[i];
  return p / static_cast<double>(to - from);
}

}  // namespace

TEST(NoiseSuppressor, MatchesASlowDirectDftReference) {
  SuppressorConfig c;
  c.n_fft = 32;
  c.noise_rise_db_per_s = 40;
  AudioClip in = white(2, 1200, 0.05f, 3);
  for (std::size_t i = 600; i < 700; ++i) in.channels[0][i] += 0.5f * static_cast<float>(std::sin(0.9 * static_cast<double>(i)));
  NoiseSuppressor s(16000, 2, c);
  const AudioClip fast = run(s, in, 50);
  const AudioClip slow = slow_reference(in, c);
  ASSERT_EQ(fast.frames(), slow.frames());
  ASSERT_GT(fast.frames(), 1100u);
  for (std::size_t ch = 0; ch < 2; ++ch)
    for (std::size_t i = 0; i < fast.frames(); ++i) ASSERT_NEAR(fast.channels[ch][i], slow.channels[ch][i], 2e-5) << ch << " " << i;
}

TEST(NoiseSuppressor, WhereItDoesNotSuppressTheStreamComesOutExactlyWhateverTheBlockSize) {
  SuppressorConfig c;
  c.oversubtraction = 1e-9;  // G = 1 everywhere
  c.gain_floor = 1;
  const AudioClip in = white(4, 5000, 0.1f, 5);
  std::vector<AudioClip> outs;
  for (std::size_t block : {1u, 37u, 160u, 5000u}) {
    NoiseSuppressor s(16000, 4, c);
    outs.push_back(run(s, in, block));
    // Everything but the last frame's worth is out, in order.
    ASSERT_GE(outs.back().frames() + s.max_latency_frames(), in.frames()) << block;
    for (std::size_t ch = 0; ch < 4; ++ch)
      for (std::size_t i = 0; i < outs.back().frames(); ++i) ASSERT_NEAR(outs.back().channels[ch][i], in.channels[ch][i], 1e-5);
  }
  for (const auto& o : outs) EXPECT_EQ(o.frames(), outs.front().frames());
  EXPECT_THROW(NoiseSuppressor(16000, 4, SuppressorConfig{false, 33}), AudioError);  // odd frame
  NoiseSuppressor s(16000, 4, c);
  EXPECT_THROW(s.push(white(2, 10, 0.1f, 1)), AudioError);  // wrong channel count
}

TEST(NoiseSuppressor, RemovesFanNoiseKeepsAToneAndTheMicrophonesDelays) {
  const std::size_t n = 48000;
  const auto fan = generate_fan_noise(n, 16000, 4);
  // A broadband burst from 2 s reaches the microphones 0, 3, 6 and 9 samples apart; fan noise on all.
  AudioClip in;
  in.sample_rate = 16000;
  const AudioClip burst = white(1, n, 0.2f, 9);
  for (std::size_t ch = 0; ch < 4; ++ch) {
    std::vector<float> x(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t d = 3 * ch;
      const float b = (i >= 32000 + d && i < 32000 + d + 4000) ? burst.channels[0][i - d] : 0.0f;
      const float tone = i >= 16000 && i < 24000 ? 0.1f * static_cast<float>(std::sin(2 * std::numbers::pi * 1000 * i / 16000.0)) : 0.0f;
      x[i] = 0.02f * fan[(i + 977 * ch) % n] + tone + b;
    }
    in.channels.push_back(std::move(x));
  }
  NoiseSuppressor s(16000, 4, SuppressorConfig{});
  const AudioClip out = run(s, in, 160);
  ASSERT_GT(out.frames(), 47000u);
  // Noise-only stretch (after the estimate settled): at least 8 dB less.
  const double noise_in = power(in.channels[0], 8000, 15000), noise_out = power(out.channels[0], 8000, 15000);
  EXPECT_LT(10 * std::log10(noise_out / noise_in), -8.0);
  // The tone keeps its level within 1.5 dB (projected on the tone, so leftover noise does not count).
  double tin = 0, tout = 0;
  for (std::size_t i = 17000; i < 23000; ++i) {
    const double t = std::sin(2 * std::numbers::pi * 1000 * i / 16000.0);
    tin += in.channels[0][i] * t;
    tout += out.channels[0][i] * t;
  }
  EXPECT_NEAR(20 * std::log10(tout / tin), 0.0, 1.5);
  // The burst's delays between microphones are where they were: cross-correlation peak lag.
  for (std::size_t ch = 1; ch < 4; ++ch) {
    int best_lag = 0;
    double best = -1;
    for (int lag = -15; lag <= 15; ++lag) {
      double r = 0;
      for (std::size_t i = 32100; i < 35900; ++i) r += out.channels[0][i] * out.channels[ch][static_cast<std::size_t>(static_cast<long>(i) + lag)];
      if (r > best) {
        best = r;
        best_lag = lag;
      }
    }
    EXPECT_EQ(best_lag, static_cast<int>(3 * ch)) << "microphone " << ch;
  }
}

TEST(NoiseSuppressor, TheWatcherWithItOnStillTimesOnsetsToTheSample) {
  const MicArray mics = MicArray::nao_default();
  const std::size_t n = 16000 * 6, onset = 40000;  // the full clip (2.5 s) and the suppressor's delay fit
  const auto fan = generate_fan_noise(n, 16000, 2);
  std::vector<float> sound(n, 0.0f);
  const AudioClip b = white(1, n, 0.06f, 12);
  for (std::size_t i = onset; i < n; ++i) sound[i] = b.channels[0][i];
  RenderOptions r;
  r.azimuth_deg = -50;
  AudioClip four = render_from_direction(sound, 16000, mics, r);
  for (std::size_t ch = 0; ch < 4; ++ch)
    for (std::size_t i = 0; i < n; ++i) four.channels[ch][i] += 0.01f * fan[(i + 331 * ch) % n];
  for (bool enabled : {false, true}) {
    WatcherConfig cfg;
    cfg.suppressor.enabled = enabled;
    SoundWatcher w(cfg, mics);
    std::vector<LoudSound> loud;
    int clips = 0;
    for (std::size_t s = 0; s < n; s += 160) {
      AudioClip block;
      block.sample_rate = 16000;
      for (const auto& ch : four.channels) block.channels.emplace_back(ch.begin() + static_cast<long>(s), ch.begin() + static_cast<long>(s + 160));
      for (auto& e : w.push(10.0 + s / 16000.0, block)) {
        if (auto* l = std::get_if<LoudSound>(&e)) loud.push_back(*l);
        if (std::holds_alternative<CapturedClip>(e)) ++clips;
      }
    }
    ASSERT_EQ(loud.size(), 1u) << "suppressor " << enabled;
    EXPECT_NEAR(loud[0].t0_s, 10.0 + onset / 16000.0, 0.003) << "suppressor " << enabled;
    EXPECT_LT(azimuth_error_deg(loud[0].azimuth_deg, -50), 10.0) << "suppressor " << enabled;
    EXPECT_EQ(clips, static_cast<int>(cfg.early_clips_s.size()) + 1);  // each early clip, then the full one
  }
}
