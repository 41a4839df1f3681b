#include "models/sound/eval/cross_validation.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <iterator>
#include <thread>
#include <chrono>
#include <cmath>

#include "models/sound/builtin_sound_classifier.hpp"
#include "models/sound/eval/grouped_folds.hpp"

namespace startle::sound::eval {

PreparedData prepare_data(const std::vector<std::filesystem::path>& dirs, const FrontendConfig& frontend, int min_clips, int min_recordings) {
  std::vector<data::Clip> labelled, background;
  PreparedData out;
  for (const auto& dir : dirs) {
    const auto index = data::index_dataset(dir);
    out.files_indexed += static_cast<int>(index.records.size());
    auto loaded = data::load_dataset(index, frontend.mel.sample_rate);
    for (auto& c : loaded.clips) labelled.push_back(std::move(c));
    for (auto& c : loaded.background) background.push_back(std::move(c));
    out.skipped.insert(out.skipped.end(), loaded.skipped.begin(), loaded.skipped.end());
  }
  out.coverage = train::decide_coverage(labelled, min_clips, min_recordings);
  auto feats = train::compute_features(labelled, out.coverage.covered, frontend);
  for (auto& f : feats) (f.label >= 0 ? out.clips : out.uncovered).push_back(std::move(f));
  out.background = train::compute_features(background, out.coverage.covered, frontend);
  spdlog::info("sound data: {} clips of {} covered classes, {} of uncovered classes, {} background, {} skipped", out.clips.size(),
               out.coverage.covered.size(), out.uncovered.size(), out.background.size(), out.skipped.size());
  return out;
}

std::vector<float> background_max_probabilities(const WindowedClassifier& model, const std::vector<train::FeatureClip>& background) {
  std::vector<float> out;
  const int w = model.frontend().window_frames, hop = std::max(1, w / 4);
  for (const auto& b : background) {
    const int t = static_cast<int>(b.log_mel_db.cols());
    for (int s = 0; s == 0 || s + w <= t; s += hop) {
      const int len = std::min(w, t - s);
      const auto p = model.classify_log_mel(b.log_mel_db.middleCols(s, len));
      out.push_back(*std::max_element(p.begin(), p.end()));
      if (len < w) break;
    }
  }
  return out;
}

nlohmann::json distribution_json(std::vector<float> v) {
  if (v.empty()) return {{"n", 0}};
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[static_cast<std::size_t>(std::lround(p * (v.size() - 1)))]; };
  double mean = 0;
  for (float x : v) mean += x;
  return {{"n", v.size()}, {"min", v.front()}, {"p25", q(0.25)}, {"median", q(0.5)}, {"p75", q(0.75)}, {"p95", q(0.95)}, {"max", v.back()},
          {"mean", mean / v.size()}};
}

CrossValidationResult cross_validate(const PreparedData& data, const train::TrainOptions& options, int k, const train::ProgressFn& progress,
                                     int jobs) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& classes = data.coverage.covered;
  std::vector<int> labels;
  std::vector<std::string> groups;
  for (const auto& c : data.clips) {
    labels.push_back(c.label);
    groups.push_back(c.group);
  }
  const auto fold = grouped_folds(labels, groups, k, options.seed);
  struct FoldOutcome {
    std::vector<Prediction> predictions;
    std::vector<float> background_max_probs;
    int size = 0;
    double accuracy = 0;
    std::exception_ptr error;
  };
  std::vector<FoldOutcome> outcomes(k);
  // Each fold depends only on its own seed, so the result is the same for any number of jobs.
  auto run_fold = [&](int f) {
    auto& out = outcomes[f];
    std::vector<train::FeatureClip> train_set, bg_train, bg_test;
    std::vector<const train::FeatureClip*> test_set;
    for (std::size_t i = 0; i < data.clips.size(); ++i) {
      if (fold[i] == f) test_set.push_back(&data.clips[i]);
      else train_set.push_back(data.clips[i]);
    }
    for (std::size_t i = 0; i < data.background.size(); ++i) (static_cast<int>(i % k) == f ? bg_test : bg_train).push_back(data.background[i]);
    spdlog::info("fold {}/{}: {} training clips, {} test clips, {} test background clips", f + 1, k, train_set.size(), test_set.size(), bg_test.size());
    auto options_f = options;
    options_f.seed = options.seed + static_cast<std::uint64_t>(f) * 1000;
    auto trained = train::train_sound_network(train_set, bg_train, classes, options_f, progress);
    BuiltinSoundClassifier model(trained.weights, trained.frontend, classes);
    int correct = 0;
    for (const auto* c : test_set) {
      Prediction p{c->label, model.classify_log_mel(c->log_mel_db), c->source, c->file};
      correct += std::max_element(p.probs.begin(), p.probs.end()) - p.probs.begin() == c->label;
      out.predictions.push_back(std::move(p));
    }
    out.size = static_cast<int>(test_set.size());
    out.accuracy = test_set.empty() ? 0 : static_cast<double>(correct) / test_set.size();
    spdlog::info("fold {}/{}: accuracy {:.3f} ({}/{}), best epoch {}", f + 1, k, out.accuracy, correct, test_set.size(), trained.best_epoch);
    out.background_max_probs = background_max_probabilities(model, bg_test);
  };
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int f; (f = next++) < k;) {
      try {
        run_fold(f);
      } catch (...) {
        outcomes[f].error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 1; j < std::clamp(jobs, 1, k); ++j) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

  CrossValidationResult r;
  for (auto& out : outcomes) {
    if (out.error) std::rethrow_exception(out.error);
    r.fold_sizes.push_back(out.size);
    r.fold_accuracy.push_back(out.accuracy);
    std::move(out.predictions.begin(), out.predictions.end(), std::back_inserter(r.predictions));
    r.background_max_probs.insert(r.background_max_probs.end(), out.background_max_probs.begin(), out.background_max_probs.end());
  }
  r.metrics = compute_metrics(classes, r.predictions);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

nlohmann::json unsure_threshold_json(const std::vector<float>& background_max, const std::vector<Prediction>& predictions) {
  float bg_max = 0;
  for (float v : background_max) bg_max = std::max(bg_max, v);
  double rec = std::min(0.9, std::ceil((bg_max + 1e-6) / 0.05) * 0.05);
  nlohmann::json table = nlohmann::json::array();
  for (double t : {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, rec}) {
    int bg_under = 0, correct = 0, correct_kept = 0, kept = 0;
    for (float v : background_max) bg_under += v < t;
    for (const auto& p : predictions) {
      const auto it = std::max_element(p.probs.begin(), p.probs.end());
      const bool ok = it - p.probs.begin() == p.label;
      correct += ok;
      if (*it >= t) {
        ++kept;
        correct_kept += ok;
      }
    }
    table.push_back({{"threshold", t},
                     {"background_rejected", background_max.empty() ? 0.0 : static_cast<double>(bg_under) / background_max.size()},
                     {"correct_clips_kept", correct ? static_cast<double>(correct_kept) / correct : 0.0},
                     {"clips_kept", predictions.empty() ? 0.0 : static_cast<double>(kept) / predictions.size()}});
  }
  return {{"recommended", rec}, {"table", table}};
}

}  // namespace startle::sound::eval
