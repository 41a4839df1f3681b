// Data preparation shared by `startle train sound` and `startle eval sound`, and k-fold
// cross-validation of the built-in trainer with recording-grouped folds. Background clips are
// dealt to folds too: each fold trains without its own background clips and scores them, so the
// reported background confidence is measured on noise the network has not seen.
#pragma once
#include <filesystem>
#include <vector>

#include "models/sound/eval/metrics.hpp"
#include "models/sound/sound_classifier.hpp"
#include "models/sound/train/sound_trainer.hpp"

namespace startle::sound::eval {

struct PreparedData {
  train::CoverageDecision coverage;
  std::vector<train::FeatureClip> clips;      // of covered classes (label = index into coverage.covered)
  std::vector<train::FeatureClip> uncovered;  // of paper classes without enough data (label -1)
  std::vector<train::FeatureClip> background;
  std::vector<std::string> skipped;
  int files_indexed = 0;
};

PreparedData prepare_data(const std::vector<std::filesystem::path>& dirs, const FrontendConfig& frontend, int min_clips, int min_recordings);

// Max class probability on background: the sub-windows (window_frames long, hop / 2 apart) of
// each clip, each classified as a clip of its own.
std::vector<float> background_max_probabilities(const WindowedClassifier& model, const std::vector<train::FeatureClip>& background);

nlohmann::json distribution_json(std::vector<float> values);

struct CrossValidationResult {
  Metrics metrics;
  std::vector<Prediction> predictions;
  std::vector<float> background_max_probs;
  std::vector<int> fold_sizes;
  std::vector<double> fold_accuracy;
  double seconds = 0;
};

// `jobs` folds train at once, each on its own thread (the result does not depend on it).
CrossValidationResult cross_validate(const PreparedData& data, const train::TrainOptions& options, int folds, const train::ProgressFn& progress = {},
                                     int jobs = 1);

// For a threshold t on the max probability: the share of background windows under t and of
// correctly classified clips at or over t; and the recommended "unsure" threshold (the smallest
// 0.05 step above every background window, capped at 0.9).
nlohmann::json unsure_threshold_json(const std::vector<float>& background_max, const std::vector<Prediction>& predictions);

}  // namespace startle::sound::eval
