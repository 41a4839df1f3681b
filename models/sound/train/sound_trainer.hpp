// Trains the built-in sound network from labelled clips: class-balanced (then recording-balanced)
// sampling, augmentation, background crops with a uniform target ("outlier exposure", so noise is
// not confidently any class), Adam with cosine decay, early stopping on a recording-grouped
// validation split, a fixed seed, and a progress line per epoch.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "models/sound/data/sound_dataset.hpp"
#include "models/sound/nn/cnn_model.hpp"
#include "models/sound/sound_frontend.hpp"
#include "models/sound/train/adam.hpp"
#include "models/sound/train/augment.hpp"

namespace startle::sound::train {

struct TrainOptions {
  std::uint64_t seed = 1;
  int max_epochs = 60;
  int patience = 20;            // epochs without a better validation score before stopping
  int batch_size = 32;
  int samples_per_epoch = 0;    // 0: twice the number of training clips
  AdamOptions adam;             // lr 1e-3 as in the paper
  double final_lr_fraction = 0.05;
  double dropout = 0.2;
  double val_fraction = 0.15;   // of each class's clips, whole recordings only; 0 disables early stopping
  double background_share = 0.1;   // of each batch: background crops with a uniform target
  double background_weight = 0.5;
  int min_clips = 10;           // a class needs this many clips ...
  int min_recordings = 5;       // ... from this many recordings to be learnt ("covered")
  AugmentOptions augment;
  nn::CnnArch arch;             // n_mels / frames / n_classes are set from the front end and data
  FrontendConfig frontend;
};

// One clip with its features, as the trainer and the evaluator use it.
struct FeatureClip {
  int label = -1;                 // index into the covered classes (-1: background / not covered)
  std::string label_name, source, group;
  std::string file;
  Eigen::MatrixXf log_mel_db;     // the front end's spectrogram of the whole clip
};

struct CoverageDecision {
  std::vector<std::string> covered;  // paper order
  std::vector<std::pair<std::string, std::string>> not_covered;  // class, reason
};
CoverageDecision decide_coverage(const std::vector<data::Clip>& clips, int min_clips, int min_recordings);

std::vector<FeatureClip> compute_features(const std::vector<data::Clip>& clips, const std::vector<std::string>& classes, const FrontendConfig& f);

struct EpochRecord {
  int epoch;
  double loss, train_accuracy, val_accuracy, val_nll, lr, seconds;
};

struct TrainResult {
  std::vector<std::string> classes;
  nn::CnnWeights weights;
  FrontendConfig frontend;      // with the band statistics of the training clips
  std::vector<EpochRecord> history;
  int best_epoch = 0;
  double best_val_accuracy = 0;
  int train_clips = 0, val_clips = 0;
  double seconds = 0;
};

using ProgressFn = std::function<void(const EpochRecord&)>;

// `clips`: labelled (label = index into `classes`); `background`: label -1.
TrainResult train_sound_network(const std::vector<FeatureClip>& clips, const std::vector<FeatureClip>& background,
                                const std::vector<std::string>& classes, const TrainOptions& options, const ProgressFn& progress = {});

// Splits clip indices into (train, validation) by whole recordings, per class, deterministically.
std::pair<std::vector<std::size_t>, std::vector<std::size_t>> grouped_validation_split(const std::vector<FeatureClip>& clips, double fraction,
                                                                                      std::uint64_t seed);

}  // namespace startle::sound::train
