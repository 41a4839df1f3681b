// What every sound back end sees: a 16 kHz mono clip -> log-mel (core/audio) -> fixed-size
// windows, each referenced to its own peak (so the input level does not matter), floored and
// normalised per mel band with statistics stored in the model; plus how window scores are pooled.
#pragma once
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "core/audio/spectrogram.hpp"

namespace startle::sound {

// Defaults: 64 mel bands, 25 ms frames every 20 ms (hop 320 at 16 kHz: half the time resolution
// of the contract's default hop, which halves the network's cost with no loss for these classes),
// 2 s windows; a 5 s clip is scored as 4 windows (at most 1.2 s apart).
inline audio::MelConfig default_sound_mel() {
  audio::MelConfig m;
  m.hop = 320;
  return m;
}

struct FrontendConfig {
  audio::MelConfig mel = default_sound_mel();  // sample rate, FFT, hop, n_mels, fmin/fmax
  int window_frames = 100;         // 2 s at hop 320
  int hop_frames = 60;             // longer clips: windows spaced at most this far apart (1.2 s)
  // "window_max": dB relative to each window's peak (level-independent, the built-in default);
  // "absolute": the dB values as they are (for ONNX models trained that way).
  std::string db_reference = "window_max";
  float floor_db = -80.0f;         // window_max: the floor relative to the peak
  std::vector<float> band_mean;    // per mel band, of the peak-referenced dB (empty: 0)
  std::vector<float> band_std;     // (empty: 1)

  void validate() const;  // throws std::invalid_argument
};

nlohmann::json frontend_to_json(const FrontendConfig& f);
FrontendConfig frontend_from_json(const nlohmann::json& j);  // throws std::invalid_argument

// An [n_mels][window_frames] row-major input plus its pooling weight.
struct FeatureWindow {
  std::vector<float> values;
  double weight = 1.0;
};

// log-mel dB of a clip (any rate / channels: mono-mixed and resampled to the config's rate first).
Eigen::MatrixXf clip_log_mel(const audio::AudioClip& clip, const FrontendConfig& f);

// Start frames of the windows over n_frames: one window when the clip fits (padded at the end
// with the floor), otherwise the fewest windows of hop <= hop_frames spread evenly from the first
// to the last frame.
std::vector<int> window_starts(int n_frames, const FrontendConfig& f);

// One window starting at `start`, peak-referenced and normalised (columns past the end are floor).
// The weight is the window's mean linear power, so near-silent windows of a long clip count little.
FeatureWindow make_window(const Eigen::MatrixXf& log_mel_db, int start, const FrontendConfig& f);
std::vector<FeatureWindow> make_windows(const Eigen::MatrixXf& log_mel_db, const FrontendConfig& f);

// Peak reference, floor and band normalisation of an already cut [n_mels][window_frames] dB block
// (shared with training so both see identical inputs).
void normalise_window(std::vector<float>& db, const FrontendConfig& f);

// Weighted mean of per-window class probabilities (weights normalised to sum to one).
std::vector<float> pool_windows(const std::vector<std::vector<float>>& window_probs, const std::vector<double>& weights);

}  // namespace startle::sound
