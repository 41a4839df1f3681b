// Trains one fear-class BiLSTM-MDN on demonstrations: truncated 20-frame windows, Adam,
// global-norm gradient clipping, recurrent dropout, a validation split by demonstration,
// early stopping on validation NLL, and a fixed seed (same data + seed → same weights).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "models/motion/motion_clip.hpp"
#include "models/motion/motion_network.hpp"

namespace startle::motion {

struct TrainOptions {
  NetShape shape;                  // paper: window 20, 64 hidden each way, 15 Gaussians
  double recurrent_dropout = 0.4;  // paper
  double fps = 15.0;               // demonstrations are resampled to this rate
  std::uint64_t seed = 1;
  int max_epochs = 60;
  int patience = 12;               // epochs without validation improvement before stopping
  int batch = 64;
  double learning_rate = 2e-3;
  double lr_decay = 0.96;          // per epoch
  double clip_norm = 5.0;          // on the global gradient norm (per-window mean loss)
  double validation_fraction = 0.2;
  // Gaussian noise (in normalised-feature units) added to the input windows only, never to the
  // targets: the net learns to pull a perturbed history back toward the data, which keeps
  // autoregressive sampling from drifting like a random walk (exposure bias).
  double input_noise = 0.1;
  double max_seconds = 0;          // wall-clock budget per class (0 = none)
  // Per clip (parallel to `clips`; empty = all 1): a window of a clip with weight w < 1 joins
  // each epoch with probability w, so its expected share of the gradient is w per window. Clips
  // of weight 1 are the primary set: the validation split and the generator's seed windows come
  // from them (when there are at least 3), so e.g. motion capture can lead and synthetic
  // demonstrations only fill in.
  std::vector<double> clip_weights;
};

struct EpochReport {
  int epoch;
  double train_nll, validation_nll, seconds;
};

struct TrainReport {
  int epochs = 0, best_epoch = 0;
  double best_validation_nll = 0, final_train_nll = 0, seconds = 0;
  std::size_t train_windows = 0, validation_windows = 0;
  std::vector<std::string> validation_ids;
};

// `clips` must all be of `fear_class` (others are an error) with at least 3 demonstrations.
// on_epoch (optional) is called after every epoch.
MotionNetwork train_motion_network(const std::vector<MotionClip>& clips, const std::string& fear_class,
                                   const TrainOptions& options, TrainReport* report = nullptr,
                                   const std::function<void(const EpochReport&)>& on_epoch = {});

}  // namespace startle::motion
