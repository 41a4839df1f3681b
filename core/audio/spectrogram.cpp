#include "core/audio/spectrogram.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/audio/audio_error.hpp"
#include "core/audio/real_fft.hpp"

namespace startle::audio {
namespace {

constexpr int kMaxFft = 1 << 18;
constexpr std::size_t kMaxSignal = std::size_t{1} << 28;

void check_stft_config(const StftConfig& c) {
  if (c.n_fft < 2 || c.n_fft > kMaxFft) throw AudioError("stft: n_fft " + std::to_string(c.n_fft) + " out of range 2.." + std::to_string(kMaxFft));
  if (c.win_length < 1 || c.win_length > c.n_fft)
    throw AudioError("stft: win_length " + std::to_string(c.win_length) + " must be in 1..n_fft");
  if (c.hop < 1) throw AudioError("stft: hop must be ≥ 1");
}

void check_signal(const std::vector<float>& s, const char* what) {
  if (s.empty()) throw AudioError(std::string(what) + ": empty signal");
  if (s.size() > kMaxSignal) throw AudioError(std::string(what) + ": signal too long");
  for (float v : s)
    if (!std::isfinite(v)) throw AudioError(std::string(what) + ": signal contains NaN or infinity");
}

}  // namespace

std::vector<float> make_window(WindowKind kind, int length) {
  if (length < 1) throw AudioError("window length must be ≥ 1");
  std::vector<float> w(static_cast<std::size_t>(length), 1.0f);
  const double two_pi = 2.0 * std::numbers::pi;
  for (int n = 0; n < length; ++n) {
    const double phase = two_pi * n / length;
    if (kind == WindowKind::hann) w[static_cast<std::size_t>(n)] = static_cast<float>(0.5 - 0.5 * std::cos(phase));
    else if (kind == WindowKind::hamming) w[static_cast<std::size_t>(n)] = static_cast<float>(0.54 - 0.46 * std::cos(phase));
  }
  return w;
}

Eigen::MatrixXcf stft(const std::vector<float>& signal, const StftConfig& config) {
  check_stft_config(config);
  check_signal(signal, "stft");
  const auto len = static_cast<long>(signal.size());
  const long n_fft = config.n_fft, hop = config.hop, win = config.win_length;
  const long pad = config.center ? n_fft / 2 : 0;
  long n_frames = 0;
  if (config.center) n_frames = 1 + len / hop;
  else if (len >= n_fft) n_frames = 1 + (len - n_fft) / hop;
  else throw AudioError("stft: signal shorter than n_fft (" + std::to_string(len) + " < " + std::to_string(n_fft) + ")");

  // The window sits in the middle of the n_fft frame, like librosa/torch.
  const std::vector<float> window = make_window(config.window, config.win_length);
  const long win_offset = (n_fft - win) / 2;
  RealFft fft(static_cast<std::size_t>(n_fft));
  std::vector<float> frame(static_cast<std::size_t>(n_fft));
  std::vector<std::complex<float>> spectrum(fft.bins());
  Eigen::MatrixXcf out(static_cast<Eigen::Index>(fft.bins()), n_frames);
  for (long t = 0; t < n_frames; ++t) {
    const long start = t * hop - pad;
    std::fill(frame.begin(), frame.end(), 0.0f);
    for (long k = 0; k < win; ++k) {
      const long idx = start + win_offset + k;
      if (idx >= 0 && idx < len) frame[static_cast<std::size_t>(win_offset + k)] = signal[static_cast<std::size_t>(idx)] * window[static_cast<std::size_t>(k)];
    }
    fft.forward(frame.data(), spectrum.data());
    for (std::size_t b = 0; b < spectrum.size(); ++b) out(static_cast<Eigen::Index>(b), t) = spectrum[b];
  }
  return out;
}

Eigen::MatrixXf power_spectrogram(const std::vector<float>& signal, const StftConfig& config) {
  return stft(signal, config).cwiseAbs2();
}

Eigen::MatrixXf power_to_db(const Eigen::MatrixXf& power, float ref_power, float top_db) {
  if (!(ref_power > 0.0f) || !std::isfinite(ref_power)) throw AudioError("power_to_db: ref_power must be positive");
  static constexpr float kFloorDb = -200.0f;
  Eigen::MatrixXf db = power.unaryExpr([ref_power](float p) {
    return std::max(kFloorDb, 10.0f * std::log10(std::max(p, 1e-30f) / ref_power));
  });
  if (top_db > 0.0f && db.size() > 0) {
    const float floor = db.maxCoeff() - top_db;
    db = db.cwiseMax(floor);
  }
  return db;
}

Eigen::MatrixXf log_spectrogram(const std::vector<float>& signal, const StftConfig& config, float top_db) {
  return power_to_db(power_spectrogram(signal, config), 1.0f, top_db);
}

double hz_to_mel(double hz) { return 2595.0 * std::log10(1.0 + hz / 700.0); }
double mel_to_hz(double mel) { return 700.0 * (std::pow(10.0, mel / 2595.0) - 1.0); }

Eigen::MatrixXf mel_filterbank(const MelConfig& c) {
  if (c.sample_rate <= 0) throw AudioError("mel: sample_rate must be positive");
  if (c.n_fft < 2 || c.n_fft > kMaxFft) throw AudioError("mel: n_fft out of range");
  if (c.n_mels < 1 || c.n_mels > 1024) throw AudioError("mel: n_mels must be in 1..1024");
  if (!(c.fmin >= 0.0f) || !(c.fmax > c.fmin) || c.fmax > c.sample_rate / 2.0f + 1e-3f)
    throw AudioError("mel: need 0 ≤ fmin < fmax ≤ sample_rate/2 (got " + std::to_string(c.fmin) + ", " +
                     std::to_string(c.fmax) + ")");
  const int bins = c.n_fft / 2 + 1;
  const double mel_lo = hz_to_mel(c.fmin), mel_hi = hz_to_mel(c.fmax);
  std::vector<double> edges(static_cast<std::size_t>(c.n_mels) + 2);
  for (std::size_t i = 0; i < edges.size(); ++i)
    edges[i] = mel_to_hz(mel_lo + (mel_hi - mel_lo) * static_cast<double>(i) / static_cast<double>(c.n_mels + 1));
  Eigen::MatrixXf fb = Eigen::MatrixXf::Zero(c.n_mels, bins);
  for (int m = 0; m < c.n_mels; ++m) {
    const double lo = edges[static_cast<std::size_t>(m)], mid = edges[static_cast<std::size_t>(m) + 1], hi = edges[static_cast<std::size_t>(m) + 2];
    for (int b = 0; b < bins; ++b) {
      const double f = static_cast<double>(b) * c.sample_rate / c.n_fft;
      double w = 0.0;
      if (f > lo && f <= mid) w = (f - lo) / (mid - lo);
      else if (f > mid && f < hi) w = (hi - f) / (hi - mid);
      fb(m, b) = static_cast<float>(w);
    }
  }
  return fb;
}

Eigen::MatrixXf log_mel_spectrogram(const std::vector<float>& mono, const MelConfig& c) {
  StftConfig s;
  s.n_fft = c.n_fft;
  s.win_length = c.win_length;
  s.hop = c.hop;
  s.window = WindowKind::hann;
  s.center = true;
  const Eigen::MatrixXf fb = mel_filterbank(c);
  const Eigen::MatrixXf mel = fb * power_spectrogram(mono, s);
  return power_to_db(mel, c.ref_power, c.top_db);
}

}  // namespace startle::audio
