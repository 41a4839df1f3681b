// Spectral noise suppression on the watcher's live 4-channel stream (audio.suppressor.enabled):
// NAO's head fan and a room's hum are stationary, a startling sound is not. Per STFT bin, a
// running noise estimate follows the smoothed power down at once and up only slowly
// (noise_rise_db_per_s), so a sudden sound is never learnt as noise; the Wiener-style gain
// G = max(floor, 1 − α·N/P) is computed from the power averaged over the microphones and applied
// alike to all of them, so their time differences — the direction of the sound — are kept.
// sqrt-Hann frames with a half-frame hop reconstruct the input exactly where G = 1. Output
// sample k is input sample k, delivered once the frames covering it are in: n_fft/2 .. n_fft
// samples later (16–32 ms at the default 512 and 16 kHz).
#pragma once
#include <complex>
#include <deque>
#include <memory>
#include <vector>

#include "core/audio/audio_clip.hpp"

namespace startle::audio {

class RealFft;

struct SuppressorConfig {
  bool enabled = false;             // the watcher runs it on the stream before onset and DOA
  int n_fft = 512;                  // frame length (even); hop n_fft/2
  double oversubtraction = 1.5;     // α
  double gain_floor = 0.1;          // −20 dB: some noise stays, so the result does not "chirp"
  double smoothing = 0.6;           // temporal smoothing of the gain (0: none)
  double power_smoothing = 0.7;     // of the power the noise estimate tracks (lowers its bias)
  double noise_rise_db_per_s = 3;   // how fast the estimate may rise (a louder fan, a new room)
};

class NoiseSuppressor {
 public:
  NoiseSuppressor(int sample_rate, std::size_t channels, const SuppressorConfig& config = {});
  ~NoiseSuppressor();
  NoiseSuppressor(NoiseSuppressor&&) noexcept;
  NoiseSuppressor& operator=(NoiseSuppressor&&) noexcept;

  // Takes a block (this many channels, the configured rate, any length) and returns the
  // samples that are final now, in order: over a stream, output sample k is input sample k.
  // Non-finite samples count as 0. Throws AudioError on a wrong channel count or unequal channels.
  AudioClip push(const AudioClip& block);
  void reset();  // forgets the stream and the noise estimate

  std::size_t hop() const { return hop_; }
  std::size_t max_latency_frames() const { return 2 * hop_; }
  const std::vector<double>& noise_estimate() const { return noise_; }  // per bin, mean over microphones

 private:
  void process_frame(AudioClip& out);

  int sample_rate_;
  std::size_t channels_, n_, hop_;
  SuppressorConfig config_;
  double rise_per_frame_;
  std::unique_ptr<RealFft> fft_;
  std::vector<float> window_;
  std::vector<std::deque<float>> in_;   // per channel: samples not yet consumed (starts with hop zeros)
  std::vector<std::vector<float>> acc_; // per channel: overlap-add accumulator, n_ long
  std::vector<std::vector<std::complex<float>>> spectra_;
  std::vector<double> smoothed_, noise_, gain_;
  std::size_t frames_ = 0;
};

// Checks a config (throws AudioError naming the bad value) without building a suppressor.
void check_suppressor_config(int sample_rate, const SuppressorConfig& config);

}  // namespace startle::audio
