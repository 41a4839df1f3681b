// Training-time augmentation in the mel-power domain, on precomputed clip spectrograms: an
// energy-guided random crop / shift with a speed (time-stretch) and pitch (mel-shift) perturbation,
// band limiting, mixing with background at a random SNR (powers add for uncorrelated sources), a
// random smooth EQ and a late-reverb tail (so the room and the microphone are not cues), then
// SpecAugment time and frequency masks on the normalised window. Between-class mixing is done by
// the trainer with these pieces.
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
  // Speed / pitch perturbation on the mel axes (a resampled recording stretches time and moves
  // every partial by the same number of mel bands, roughly): time stretch by a factor in
  // [1/(1+s), 1+s] and a mel shift of up to this many bands, each with its probability.
  double stretch_probability = 0.5, stretch_max = 0.2;
  double pitch_probability = 0.5, pitch_max_bands = 2.5;
  // Between-class mixing (mixup in the power domain): with this probability a crop of another
  // class is added 0..mixup_max_rel_db below it; the target is the power share of each.
  double mixup_probability = 0.25, mixup_max_rel_db = 12;
  // Band limiting: recordings made at 8-11 kHz (game and phone clips) have nothing above 4-5.5 kHz;
  // with this probability everything above a random cutoff in [min, fmax] is removed.
  double bandlimit_probability = 0.25, bandlimit_min_hz = 3500;
};

// Removes (-60 dB) the mel bands whose centre lies above a random cutoff, with the options'
// probability, in place.
void band_limit(Eigen::MatrixXf& crop, const audio::MelConfig& mel, const AugmentOptions& o, std::mt19937& rng);

// Crop length to draw before stretching to `frames` (factor from the options; 1 when disabled).
int stretched_crop_frames(int frames, const AugmentOptions& o, std::mt19937& rng);

// Linear interpolation of `power`'s columns onto `frames` columns (time stretch).
Eigen::MatrixXf resample_frames(const Eigen::MatrixXf& power, int frames);

// Moves every row by `bands` mel bands (fractional, linear interpolation; edges repeat).
Eigen::MatrixXf shift_bands(const Eigen::MatrixXf& power, double bands);

// Linear mel power [n_mels][frames] of a clip (10^(dB/10), 0 where the dB is -inf).
Eigen::MatrixXf db_to_power(const Eigen::MatrixXf& db);

// A window-sized crop of `power`: clips shorter than the window land at a random offset in silence;
// longer ones start at a random place, favouring loud stretches (weight ~ sqrt of window power).
Eigen::MatrixXf random_crop(const Eigen::MatrixXf& power, int frames, std::mt19937& rng);

// Everything before normalisation, in place on a crop. `backgrounds` may be empty.
// Random mel shift (pitch) with the options' probability, in place.
void pitch_perturb(Eigen::MatrixXf& crop, const AugmentOptions& o, std::mt19937& rng);

void augment_power(Eigen::MatrixXf& crop, const std::vector<Eigen::MatrixXf>& backgrounds, double hop_s, const AugmentOptions& o,
                   std::mt19937& rng);

// Crop (power) -> normalised network input (the front end's normalise_window), row-major.
std::vector<float> power_to_input(const Eigen::MatrixXf& crop, const FrontendConfig& f);

void spec_augment(std::vector<float>& input, int n_mels, int frames, const AugmentOptions& o, std::mt19937& rng);

}  // namespace startle::sound::train
