// `startle eval sound`: score a sound model on a dataset folder, or (--folds K) cross-validate the
// built-in trainer with recording-grouped folds. Prints accuracy, top-2 accuracy, per-class
// precision / recall, the confusion matrix, per-source accuracy and background confidence.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <memory>

#include "core/audio/audio_clip.hpp"
#include "core/audio/clip_dataset.hpp"
#include "core/util/percentile.hpp"
#include "models/sound/eval/confusion_image.hpp"
#include "models/sound/eval/cross_validation.hpp"
#include "models/sound/sound_classifier.hpp"
#include "models/sound/train/train_options_json.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"
#include "server/product/product_pipeline.hpp"

namespace {

using namespace startle::sound;

struct EvalSoundOptions {
  std::vector<std::string> data;
  std::string model, png, config;
  std::vector<std::string> train_options, overrides;
  int folds = 0, epochs = startle::sound::train::TrainOptions{}.max_epochs, min_clips = 10, min_recordings = 5, jobs = 1;
  std::uint64_t seed = 1;
  bool json = false;
  bool early_policy = false;
  bool per_file = false;
};

// A trial's view of a recording: from the watcher's pre-roll before the clip's main onset to
// `after_s` after it (zero-padded where the recording is shorter), as the watcher captures it.
std::vector<float> as_captured(const std::vector<float>& x, int rate, double pre_roll_s, double after_s) {
  const auto onset = static_cast<long>(startle::audio::main_onset_sample(x, rate));
  const long from = onset - static_cast<long>(pre_roll_s * rate), to = onset + static_cast<long>(after_s * rate);
  std::vector<float> out;
  out.reserve(static_cast<std::size_t>(to - from));
  for (long i = from; i < to; ++i) out.push_back(i >= 0 && i < static_cast<long>(x.size()) ? x[static_cast<std::size_t>(i)] : 0.0f);
  return out;
}

nlohmann::json not_covered_json(const std::vector<std::string>& classes, const std::vector<std::pair<std::string, std::vector<float>>>& clips) {
  std::map<std::string, std::map<std::string, int>> predicted;
  std::map<std::string, int> n;
  for (const auto& [label, p] : clips) {
    ++n[label];
    ++predicted[label][classes[std::max_element(p.begin(), p.end()) - p.begin()]];
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [label, count] : n) out[label] = {{"n", count}, {"predicted_as", predicted[label]}};
  return out;
}

int run_folds(const EvalSoundOptions& o) {
  train::TrainOptions t;
  t.seed = o.seed;
  t.max_epochs = o.epochs;
  t.min_clips = o.min_clips;
  t.min_recordings = o.min_recordings;
  train::apply_train_option_overrides(t, o.train_options);
  auto data = eval::prepare_data({o.data.begin(), o.data.end()}, t.frontend, t.min_clips, t.min_recordings);
  auto cv = eval::cross_validate(data, t, o.folds, [&](const train::EpochRecord& r) {
    spdlog::info("  epoch {:3d}: loss {:.4f} train acc {:.3f} val acc {:.3f} val nll {:.3f} ({:.1f} s)", r.epoch, r.loss, r.train_accuracy, r.val_accuracy,
                 r.val_nll, r.seconds);
  }, o.jobs);
  auto j = eval::metrics_to_json(cv.metrics);
  nlohmann::json not_covered = nlohmann::json::object();
  for (const auto& [cls, why] : data.coverage.not_covered) not_covered[cls] = why;
  j["mode"] = "cross_validation";
  j["folds"] = o.folds;
  j["fold_accuracy"] = cv.fold_accuracy;
  j["fold_sizes"] = cv.fold_sizes;
  j["seed"] = o.seed;
  j["training_options"] = train::train_options_to_json(t);
  j["classes"] = data.coverage.covered;
  j["not_covered"] = not_covered;
  j["background_max_prob"] = eval::distribution_json(cv.background_max_probs);
  j["unsure_threshold"] = eval::unsure_threshold_json(cv.background_max_probs, cv.predictions);
  j["skipped"] = data.skipped.size();
  j["skipped_files"] = data.skipped;
  j["seconds"] = cv.seconds;
  if (!o.png.empty()) eval::write_confusion_png(cv.metrics, o.png);
  startle::cli::print_result(j, o.json);
  return 0;
}

int run_model(const EvalSoundOptions& o) {
  // Without --model: the classifier the product runs (sound.model of the config).
  const auto model_file = o.model.empty() ? std::filesystem::path(startle::cli::load_command_config(o.config, o.overrides).at("sound.model").get<std::string>())
                                          : std::filesystem::path(o.model);
  const auto model = load_sound_classifier(model_file);
  // --early-policy: each recording as the trial hears it: the early clips in turn, deciding on the
  // first the trial's early decision rule accepts, else on the full clip; with the config's clip
  // lengths.
  double pre_roll_s = 1, full_s = 2.5;
  startle::pipeline::EarlyDecisionRule rule;
  std::vector<double> points;  // the early clips' ends after the onset, before the full clip's
  if (o.early_policy) {
    const auto cfg = startle::cli::load_command_config(o.config, o.overrides);
    pre_roll_s = cfg.at("audio.pre_roll_s").get<double>();
    full_s = cfg.at("audio.post_onset_s").get<double>();
    rule = startle::pipeline::early_decision_rule(cfg);
    for (double t : cfg.at("audio.early_clips_s").get<std::vector<double>>())
      if (t < full_s) points.push_back(t);
  }
  int early_taken = 0, full_right = 0, policy_n = 0;
  std::vector<int> point_right(points.size(), 0), point_taken(points.size(), 0);
  std::vector<double> decision_s;  // after the onset, per scored recording
  const auto& classes = model->class_names();
  std::vector<eval::Prediction> predictions;
  std::vector<std::pair<std::string, std::vector<float>>> uncovered;
  std::vector<float> background_max;
  std::vector<std::string> skipped;
  for (const auto& dir : o.data) {
    auto loaded = data::load_dataset(data::index_dataset(dir), 16000);
    skipped.insert(skipped.end(), loaded.skipped.begin(), loaded.skipped.end());
    auto classify = [&](const data::Clip& c) {
      startle::audio::AudioClip clip;
      clip.sample_rate = 16000;
      clip.channels.push_back(c.samples);
      return model->classify(clip);
    };
    auto top = [](const std::vector<float>& p) { return static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin()); };
    for (auto c : loaded.clips) {
      const auto it = std::find(classes.begin(), classes.end(), c.record.label);
      std::vector<float> p;
      if (o.early_policy) {
        const std::vector<float> original = c.samples;
        auto heard_until = [&](double after_s) {
          c.samples = as_captured(original, 16000, pre_roll_s, after_s);
          return classify(c);
        };
        std::vector<std::vector<float>> early;
        for (double t : points) early.push_back(heard_until(t));
        auto full = heard_until(full_s);
        std::size_t decided = points.size();  // the full clip
        for (std::size_t k = 0; k < points.size() && decided == points.size(); ++k)
          if (startle::pipeline::early_clip_decides(rule, early[k], k > 0 ? early[k - 1] : std::vector<float>{})) decided = k;
        if (it != classes.end()) {
          const int truth = static_cast<int>(it - classes.begin());
          ++policy_n;
          for (std::size_t k = 0; k < points.size(); ++k) point_right[k] += top(early[k]) == truth;
          full_right += top(full) == truth;
          if (decided < points.size()) {
            ++early_taken;
            ++point_taken[decided];
          }
          decision_s.push_back(decided < points.size() ? points[decided] : full_s);
        }
        p = decided < points.size() ? std::move(early[decided]) : std::move(full);
      } else {
        p = classify(c);
      }
      if (it == classes.end()) uncovered.emplace_back(c.record.label, std::move(p));
      else predictions.push_back({static_cast<int>(it - classes.begin()), std::move(p), c.record.source, c.record.file.string()});
    }
    for (const auto& c : loaded.background) {
      const auto p = classify(c);
      background_max.push_back(*std::max_element(p.begin(), p.end()));
    }
  }
  const auto metrics = eval::compute_metrics(classes, predictions);
  auto j = eval::metrics_to_json(metrics);
  j["mode"] = "model";
  j["model"] = model_file.string();
  j["classes"] = classes;
  j["not_covered"] = not_covered_json(classes, uncovered);
  if (o.per_file) {
    // Each scored clip: its label, the answer (top class and its probability) and the label's probability.
    nlohmann::json files = nlohmann::json::array();
    for (const auto& pr : predictions) {
      const auto top = static_cast<std::size_t>(std::max_element(pr.probs.begin(), pr.probs.end()) - pr.probs.begin());
      files.push_back({{"file", pr.file}, {"label", classes[static_cast<std::size_t>(pr.label)]}, {"predicted", classes[top]},
                       {"p", pr.probs[top]}, {"p_label", pr.probs[static_cast<std::size_t>(pr.label)]}});
    }
    j["files"] = files;
  }
  j["background_max_prob"] = eval::distribution_json(background_max);
  if (o.early_policy && policy_n > 0) {
    nlohmann::json per_point = nlohmann::json::array();
    for (std::size_t k = 0; k < points.size(); ++k)
      per_point.push_back({{"after_s", points[k]}, {"accuracy", static_cast<double>(point_right[k]) / policy_n},
                           {"decided_share", static_cast<double>(point_taken[k]) / policy_n}});
    j["early_policy"] = {{"early_clips_s", points}, {"full_clip_s", full_s}, {"early_min_probability", rule.min_probability},
                         {"early_agree_min_probability", rule.agree_min_probability},
                         {"accuracy_early_clip", points.empty() ? nlohmann::json(nullptr) : nlohmann::json(per_point[0]["accuracy"])},
                         {"accuracy_full_clip", static_cast<double>(full_right) / policy_n},
                         {"early_share", static_cast<double>(early_taken) / policy_n},
                         {"decision_after_onset_s_median", startle::interpolated_percentile(decision_s, 0.5)},
                         {"points", per_point}, {"n", policy_n}};
  }
  j["skipped"] = skipped.size();
  j["skipped_files"] = skipped;
  if (!o.png.empty()) eval::write_confusion_png(metrics, o.png);
  startle::cli::print_result(j, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "sound", "Evaluate the sound classifier (or cross-validate its trainer)", [](CLI::App& app) {
  auto o = std::make_shared<EvalSoundOptions>();
  app.add_option("--data", o->data, "dataset folder (metadata.csv, ESC-50 or class folders); repeatable")->required()->check(CLI::ExistingDirectory);
  app.add_option("--model", o->model, "model file (built-in archive or ONNX sidecar .json); default: sound.model of the config");
  startle::cli::add_config_options(app, o->config, o->overrides);
  app.add_option("--folds", o->folds, "k-fold cross-validation of the trainer instead of scoring a model")->check(CLI::Range(2, 100));
  app.add_option("--seed", o->seed, "random seed (folds and training)");
  app.add_option("--epochs", o->epochs, "maximum epochs per fold")->check(CLI::Range(1, 10000));
  app.add_option("--min-clips", o->min_clips, "clips a class needs to be learnt (folds)")->check(CLI::Range(2, 100000));
  app.add_option("--min-recordings", o->min_recordings, "recordings a class needs to be learnt (folds)")->check(CLI::Range(1, 100000));
  app.add_option("--confusion-png", o->png, "also draw the confusion matrix into this PNG");
  app.add_flag("--early-policy", o->early_policy,
               "score each recording as a trial hears it: the first early clip (audio.early_clips_s after its onset) whose top "
               "class reaches sound.early_min_probability (or two in a row name the same class with sound.early_agree_min_probability), "
               "else the full clip (audio.post_onset_s)");
  app.add_flag("--per-file", o->per_file, "also list every scored clip: file, label, predicted class, its probability (p) and the label's (p_label)");
  app.add_option("--option", o->train_options, "training option for the folds, KEY.PATH=VALUE (e.g. augment.pitch_probability=0); repeatable");
  app.add_option("--jobs", o->jobs, "folds trained at once, one thread each (same result for any value)")->check(CLI::Range(1, 64));
  startle::cli::add_json_flag(app, o->json);
  return [o] {
    if (o->folds && !o->model.empty()) throw startle::cli::UsageError("--folds trains its own models; it cannot be combined with --model");
    if (!o->folds && !o->train_options.empty()) throw startle::cli::UsageError("--option sets how the folds train; it needs --folds");
    if (o->folds && o->per_file) throw startle::cli::UsageError("--per-file lists a model's answers; it cannot be combined with --folds");
    if (o->folds && o->early_policy) throw startle::cli::UsageError("--early-policy scores a model; it cannot be combined with --folds");
    return o->folds ? run_folds(*o) : run_model(*o);
  };
}}};

}  // namespace
