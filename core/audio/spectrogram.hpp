// Time-frequency features: STFT, power and log-power spectrograms and the log-mel
// spectrogram the sound classifier consumes. FFTs by FFTW3 (float).
#pragma once
#include <Eigen/Core>
#include <complex>
#include <vector>

namespace startle::audio {

enum class WindowKind { hann, hamming, rectangular };

struct StftConfig {
  int n_fft = 512;       // FFT size (window zero-padded to it)
  int win_length = 400;  // analysis window length, ≤ n_fft
  int hop = 160;
  WindowKind window = WindowKind::hann;
  // true: frame t is centred on sample t·hop (signal zero-padded by n_fft/2 on both sides),
  // so n_frames = 1 + len/hop; false: frames start at t·hop, n_frames = 1 + (len − n_fft)/hop.
  bool center = true;
};

struct MelConfig {
  int sample_rate = 16000;
  int n_fft = 512;
  int win_length = 400;
  int hop = 160;
  int n_mels = 64;
  float fmin = 50, fmax = 8000;
  float top_db = 80;       // floor at max − top_db; ≤ 0 disables the floor
  float ref_power = 1.0f;  // dB reference: 10·log10(power / ref_power)
};

// Periodic window of `length` samples (the STFT convention).
std::vector<float> make_window(WindowKind kind, int length);

// (n_fft/2 + 1) × n_frames complex spectrum. Throws AudioError on bad config or empty input.
Eigen::MatrixXcf stft(const std::vector<float>& signal, const StftConfig& config);
// |X|² of the STFT, same shape.
Eigen::MatrixXf power_spectrogram(const std::vector<float>& signal, const StftConfig& config);
// 10·log10(power / ref_power), floored at max − top_db (top_db ≤ 0: floored at −200 dB only).
Eigen::MatrixXf power_to_db(const Eigen::MatrixXf& power, float ref_power = 1.0f, float top_db = 80.0f);
Eigen::MatrixXf log_spectrogram(const std::vector<float>& signal, const StftConfig& config, float top_db = 80.0f);

// HTK mel scale: mel = 2595·log10(1 + f/700).
double hz_to_mel(double hz);
double mel_to_hz(double mel);
// n_mels × (n_fft/2 + 1) triangular filters, peak 1, centres equally spaced in mel between
// fmin and fmax (n_mels + 2 edge points).
Eigen::MatrixXf mel_filterbank(const MelConfig& config);
// n_mels × n_frames log-mel power spectrogram in dB (Hann window, centred frames).
Eigen::MatrixXf log_mel_spectrogram(const std::vector<float>& mono, const MelConfig& config);

}  // namespace startle::audio
