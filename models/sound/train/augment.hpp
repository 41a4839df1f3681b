// Training-time augmentation in the mel-power domain, on precomputed clip spectrograms: an
// energy-guided random crop / shift, mixing with background at a random SNR (powers add for
// uncorrelated sources), a random smooth EQ and a late-reverb tail (so the room and the microphone
// are not cues), then SpecAugment time and frequency masks on the normalised window.
#pragma once
#include <Eigen/Core>
#include <random>
#include <vector>

#include "models/sound/sound_frontend.hpp"

namespace startle::sound::train {

struct AugmentOptions {
  double mix_probability = 0.5;
  double snr_min_db = 5, snr_max_db = 30;
  double synthetic_noise_share = 0.4;  // of the mixes: coloured noise instead of a background clip
  double eq_max_db = 4;
  double reverb_probability = 0.25, rt60_max_s = 0.8;
  int time_masks = 1, time_mask_max = 10;   // frames (20 ms each)
  int freq_masks = 1, freq_mask_max = 6;
};

// Linear mel power [n_mels][frames] of a clip (10^(dB/10), 0 where the dB is -inf).
Eigen::MatrixXf db_to_power(const Eigen::MatrixXf& db);

// A window-sized crop of `power`: clips shorter than the window land at a random offset in silence;
// longer ones start at a random place, favouring loud stretches (weight ~ sqrt of window power).
Eigen::MatrixXf random_crop(const Eigen::MatrixXf& power, int frames, std::mt19937& rng);

// Everything before normalisation, in place on a crop. `backgrounds` may be empty.
void augment_power(Eigen::MatrixXf& crop, const std::vector<Eigen::MatrixXf>& backgrounds, double hop_s, const AugmentOptions& o,
                   std::mt19937& rng);

// Crop (power) -> normalised network input (the front end's normalise_window), row-major.
std::vector<float> power_to_input(const Eigen::MatrixXf& crop, const FrontendConfig& f);

void spec_augment(std::vector<float>& input, int n_mels, int frames, const AugmentOptions& o, std::mt19937& rng);

}  // namespace startle::sound::train
