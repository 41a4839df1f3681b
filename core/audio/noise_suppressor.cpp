#include "core/audio/noise_suppressor.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "core/audio/audio_error.hpp"
#include "core/audio/real_fft.hpp"

namespace startle::audio {

NoiseSuppressor::NoiseSuppressor(int sample_rate, const SuppressorConfig& config) : sample_rate_(sample_rate), config_(config) {
  if (sample_rate <= 0) throw AudioError("suppressor: bad sample rate");
  if (config.n_fft < 16 || config.n_fft > 16384 || config.n_fft % 2 != 0) throw AudioError("suppressor: n_fft must be even, 16..16384");
  if (!(config.oversubtraction > 0 && config.oversubtraction < 20)) throw AudioError("suppressor: oversubtraction must be in (0, 20)");
  if (!(config.gain_floor >= 0 && config.gain_floor <= 1)) throw AudioError("suppressor: gain_floor must be in [0, 1]");
  if (!(config.smoothing >= 0 && config.smoothing < 1)) throw AudioError("suppressor: smoothing must be in [0, 1)");
  window_.resize(static_cast<std::size_t>(config.n_fft));
  for (std::size_t i = 0; i < window_.size(); ++i)
    window_[i] = static_cast<float>(std::sin(std::numbers::pi * static_cast<double>(i) / config.n_fft));  // sqrt of periodic Hann
}

void NoiseSuppressor::learn(const std::vector<float>& noise_mono) {
  const auto n = static_cast<std::size_t>(config_.n_fft);
  if (noise_mono.size() < n) throw AudioError("suppressor: noise sample shorter than one frame (" + std::to_string(n) + " samples)");
  RealFft fft(n);
  std::vector<float> buf(n);
  std::vector<std::complex<float>> X(fft.bins());
  std::vector<double> acc(fft.bins(), 0.0);
  int frames = 0;
  for (std::size_t s = 0; s + n <= noise_mono.size(); s += n / 2, ++frames) {
    for (std::size_t i = 0; i < n; ++i) {
      const float v = noise_mono[s + i];
      if (!std::isfinite(v)) throw AudioError("suppressor: noise sample contains NaN or infinity");
      buf[i] = v * window_[i];
    }
    fft.forward(buf.data(), X.data());
    for (std::size_t k = 0; k < X.size(); ++k) acc[k] += std::norm(X[k]);
  }
  for (auto& a : acc) a /= frames;
  noise_ = std::move(acc);
}

std::vector<float> NoiseSuppressor::suppress(const std::vector<float>& mono) const {
  if (!has_profile()) throw AudioError("suppressor: no noise profile learned");
  for (float v : mono)
    if (!std::isfinite(v)) throw AudioError("suppressor: input contains NaN or infinity");
  if (mono.empty()) return {};
  const auto n = static_cast<std::size_t>(config_.n_fft);
  const std::size_t hop = n / 2;
  // Pad so every input sample is covered by two frames (the window pair sums to 1).
  const std::size_t padded = hop + mono.size() + n;
  std::vector<float> in(padded, 0.0f), out(padded, 0.0f);
  std::copy(mono.begin(), mono.end(), in.begin() + static_cast<long>(hop));
  RealFft fft(n);
  std::vector<float> buf(n);
  std::vector<std::complex<float>> X(fft.bins());
  std::vector<double> gain(fft.bins(), 1.0);
  for (std::size_t s = 0; s + n <= padded; s += hop) {
    for (std::size_t i = 0; i < n; ++i) buf[i] = in[s + i] * window_[i];
    fft.forward(buf.data(), X.data());
    for (std::size_t k = 0; k < X.size(); ++k) {
      const double p = std::norm(X[k]);
      const double g = p > 0 ? std::max(config_.gain_floor, 1.0 - config_.oversubtraction * noise_[k] / p) : config_.gain_floor;
      gain[k] = config_.smoothing * gain[k] + (1 - config_.smoothing) * g;
      X[k] *= static_cast<float>(gain[k]);
    }
    fft.inverse(X.data(), buf.data());
    for (std::size_t i = 0; i < n; ++i) out[s + i] += buf[i] * window_[i];
  }
  std::vector<float> result(out.begin() + static_cast<long>(hop), out.begin() + static_cast<long>(hop + mono.size()));
  for (auto& v : result) v = std::clamp(v, -1.0f, 1.0f);
  return result;
}

}  // namespace startle::audio
