#include "core/audio/noise_suppressor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/audio/audio_error.hpp"
#include "core/audio/real_fft.hpp"

namespace startle::audio {

void check_suppressor_config(int sample_rate, const SuppressorConfig& c) {
  if (sample_rate <= 0) throw AudioError("suppressor: bad sample rate");
  if (c.n_fft < 16 || c.n_fft > 16384 || c.n_fft % 2 != 0) throw AudioError("suppressor: n_fft must be even, 16..16384");
  if (!(c.oversubtraction > 0 && c.oversubtraction < 20)) throw AudioError("suppressor: oversubtraction must be in (0, 20)");
  if (!(c.gain_floor >= 0 && c.gain_floor <= 1)) throw AudioError("suppressor: gain_floor must be in [0, 1]");
  if (!(c.smoothing >= 0 && c.smoothing < 1)) throw AudioError("suppressor: smoothing must be in [0, 1)");
  if (!(c.power_smoothing >= 0 && c.power_smoothing < 1)) throw AudioError("suppressor: power_smoothing must be in [0, 1)");
  if (!(c.noise_rise_db_per_s > 0 && c.noise_rise_db_per_s <= 100)) throw AudioError("suppressor: noise_rise_db_per_s must be in (0, 100]");
}

NoiseSuppressor::NoiseSuppressor(int sample_rate, std::size_t channels, const SuppressorConfig& config)
    : sample_rate_(sample_rate), channels_(channels), config_(config) {
  check_suppressor_config(sample_rate, config);
  if (channels < 1 || channels > 64) throw AudioError("suppressor: 1..64 channels");
  n_ = static_cast<std::size_t>(config.n_fft);
  hop_ = n_ / 2;
  rise_per_frame_ = std::pow(10.0, config.noise_rise_db_per_s * static_cast<double>(hop_) / sample_rate / 10.0);
  fft_ = std::make_unique<RealFft>(n_);
  window_.resize(n_);
  for (std::size_t i = 0; i < n_; ++i)
    window_[i] = static_cast<float>(std::sin(std::numbers::pi * static_cast<double>(i) / static_cast<double>(n_)));  // sqrt periodic Hann
  spectra_.assign(channels_, std::vector<std::complex<float>>(fft_->bins()));
  reset();
}

NoiseSuppressor::~NoiseSuppressor() = default;
NoiseSuppressor::NoiseSuppressor(NoiseSuppressor&&) noexcept = default;
NoiseSuppressor& NoiseSuppressor::operator=(NoiseSuppressor&&) noexcept = default;

void NoiseSuppressor::reset() {
  // A frame of zeros in front: the first emitted half-frame is then input sample 0 onwards.
  in_.assign(channels_, std::deque<float>(hop_, 0.0f));
  acc_.assign(channels_, std::vector<float>(n_, 0.0f));
  smoothed_.assign(fft_->bins(), 0.0);
  noise_.assign(fft_->bins(), 0.0);
  gain_.assign(fft_->bins(), 1.0);
  frames_ = 0;
}

AudioClip NoiseSuppressor::push(const AudioClip& block) {
  if (block.channel_count() != channels_)
    throw AudioError("suppressor: need " + std::to_string(channels_) + " channels, got " + std::to_string(block.channel_count()));
  check_clip(block, "suppressor block");
  for (std::size_t c = 0; c < channels_; ++c)
    for (float v : block.channels[c]) in_[c].push_back(std::isfinite(v) ? v : 0.0f);  // as the watcher does
  AudioClip out;
  out.sample_rate = block.sample_rate;
  out.channels.assign(channels_, {});
  while (in_[0].size() >= n_) process_frame(out);
  return out;
}

void NoiseSuppressor::process_frame(AudioClip& out) {
  std::vector<float> buf(n_);
  std::vector<double> p(fft_->bins(), 0.0);
  for (std::size_t c = 0; c < channels_; ++c) {
    for (std::size_t i = 0; i < n_; ++i) buf[i] = in_[c][i] * window_[i];
    fft_->forward(buf.data(), spectra_[c].data());
    for (std::size_t k = 0; k < p.size(); ++k) p[k] += std::norm(spectra_[c][k]) / static_cast<double>(channels_);
  }
  for (std::size_t k = 0; k < p.size(); ++k) {
    // Smoothed power; the noise follows its minimum, rising at most rise_per_frame_ per frame.
    const double s = frames_ == 0 ? p[k] : config_.power_smoothing * smoothed_[k] + (1 - config_.power_smoothing) * p[k];
    smoothed_[k] = s;
    noise_[k] = frames_ == 0 ? s : std::min(s, noise_[k] * rise_per_frame_);
    const double g = p[k] > 0 ? std::max(config_.gain_floor, 1.0 - config_.oversubtraction * noise_[k] / p[k]) : config_.gain_floor;
    gain_[k] = config_.smoothing * gain_[k] + (1 - config_.smoothing) * g;
  }
  for (std::size_t c = 0; c < channels_; ++c) {
    for (std::size_t k = 0; k < p.size(); ++k) spectra_[c][k] *= static_cast<float>(gain_[k]);
    fft_->inverse(spectra_[c].data(), buf.data());
    auto& acc = acc_[c];
    for (std::size_t i = 0; i < n_; ++i) acc[i] += buf[i] * window_[i];
    // The first half is final now (covered by this frame and the one before).
    if (frames_ > 0) out.channels[c].insert(out.channels[c].end(), acc.begin(), acc.begin() + static_cast<long>(hop_));
    std::copy(acc.begin() + static_cast<long>(hop_), acc.end(), acc.begin());
    std::fill(acc.begin() + static_cast<long>(hop_), acc.end(), 0.0f);
    in_[c].erase(in_[c].begin(), in_[c].begin() + static_cast<long>(hop_));
  }
  ++frames_;
}

}  // namespace startle::audio
