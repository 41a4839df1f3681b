// Spectral noise suppression for the classifier's clip: a noise power profile learned from
// the pre-roll (robot fan, room), then a Wiener-style gain per STFT bin with a gain floor
// (the paper removed NAO's fan noise before classification).
#pragma once
#include <vector>

namespace startle::audio {

struct SuppressorConfig {
  int n_fft = 512;                // sqrt-Hann analysis/synthesis, hop n_fft/2 (perfect reconstruction)
  double oversubtraction = 1.5;   // α in G = max(floor, 1 − α·N/|X|²)
  double gain_floor = 0.1;        // −20 dB: keeps some noise so the result does not "chirp"
  double smoothing = 0.6;         // temporal smoothing of the gain (0: none)
};

class NoiseSuppressor {
 public:
  explicit NoiseSuppressor(int sample_rate, const SuppressorConfig& config = {});

  // Learns (replaces) the noise profile from noise-only audio, ≥ one FFT frame long.
  void learn(const std::vector<float>& noise_mono);
  int sample_rate() const { return sample_rate_; }
  bool has_profile() const { return !noise_.empty(); }
  const std::vector<double>& noise_profile() const { return noise_; }  // power per bin

  // Same length as the input. Throws AudioError without a profile or on non-finite input.
  std::vector<float> suppress(const std::vector<float>& mono) const;

 private:
  int sample_rate_;
  SuppressorConfig config_;
  std::vector<float> window_;
  std::vector<double> noise_;
};

}  // namespace startle::audio
