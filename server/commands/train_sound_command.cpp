// `startle train sound`: train the built-in sound network on one or more dataset folders
// (metadata.csv, ESC-50 or class-folder layout) and write the model (optionally also as ONNX).
#include <spdlog/spdlog.h>

#include <memory>

#include "models/sound/builtin_sound_classifier.hpp"
#include "models/sound/eval/cross_validation.hpp"
#include "models/sound/onnx/onnx_export.hpp"
#include "models/sound/train/train_options_json.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct TrainSoundOptions {
  std::vector<std::string> data;
  std::string out, onnx;
  std::vector<std::string> train_options;
  std::uint64_t seed = 1;
  int epochs = startle::sound::train::TrainOptions{}.max_epochs, patience = startle::sound::train::TrainOptions{}.patience, min_clips = 10,
      min_recordings = 5;
  bool json = false;
};

int run(const TrainSoundOptions& o) {
  using namespace startle::sound;
  train::TrainOptions t;
  t.seed = o.seed;
  t.max_epochs = o.epochs;
  t.patience = o.patience;
  t.min_clips = o.min_clips;
  t.min_recordings = o.min_recordings;
  train::apply_train_option_overrides(t, o.train_options);
  std::vector<std::filesystem::path> dirs(o.data.begin(), o.data.end());
  auto data = eval::prepare_data(dirs, t.frontend, t.min_clips, t.min_recordings);
  for (const auto& [cls, why] : data.coverage.not_covered) spdlog::info("not covered: {} ({})", cls, why);
  const auto result = train::train_sound_network(data.clips, data.background, data.coverage.covered, t, [&](const train::EpochRecord& r) {
    spdlog::info("epoch {:3d}/{}: loss {:.4f}  train acc {:.3f}  val balanced acc {:.3f}  val nll {:.3f}  lr {:.2e}  {:.1f} s", r.epoch, t.max_epochs,
                 r.loss, r.train_accuracy, r.val_accuracy, r.val_nll, r.lr, r.seconds);
  });
  nlohmann::json not_covered = nlohmann::json::object();
  for (const auto& [cls, why] : data.coverage.not_covered) not_covered[cls] = why;
  nlohmann::json extra{{"training",
                        {{"command", "startle train sound"}, {"data", o.data}, {"seed", o.seed}, {"max_epochs", o.epochs}, {"best_epoch", result.best_epoch},
                         {"best_val_balanced_accuracy", result.best_val_accuracy}, {"train_clips", result.train_clips}, {"val_clips", result.val_clips},
                         {"min_clips", o.min_clips}, {"min_recordings", o.min_recordings}, {"not_covered", not_covered},
                         {"options", train::train_options_to_json(t)}}}};
  save_builtin_sound_model(o.out, result.weights, result.frontend, result.classes, extra);
  if (!o.onnx.empty()) {
    BuiltinSoundClassifier model(result.weights, result.frontend, result.classes);
    onnx::export_onnx(model, o.onnx);
  }
  startle::cli::print_result({{"out", o.out}, {"onnx", o.onnx}, {"classes", result.classes}, {"not_covered", not_covered},
                              {"train_clips", result.train_clips}, {"val_clips", result.val_clips}, {"background_clips", data.background.size()},
                              {"skipped", data.skipped.size()}, {"skipped_files", data.skipped}, {"epochs_run", result.history.size()},
                              {"best_epoch", result.best_epoch}, {"best_val_balanced_accuracy", result.best_val_accuracy}, {"seconds", result.seconds}},
                             o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"train", "sound", "Train the built-in sound classifier", [](CLI::App& app) {
  auto o = std::make_shared<TrainSoundOptions>();
  app.add_option("--data", o->data, "dataset folder (metadata.csv, ESC-50 or class folders); repeatable")->required()->check(CLI::ExistingDirectory);
  app.add_option("--out", o->out, "model file to write (tensor archive)")->required();
  app.add_option("--onnx", o->onnx, "also export ONNX: the sidecar JSON to write (the .onnx goes next to it)");
  app.add_option("--seed", o->seed, "random seed");
  app.add_option("--epochs", o->epochs, "maximum epochs")->check(CLI::Range(1, 10000));
  app.add_option("--patience", o->patience, "early-stopping patience in epochs")->check(CLI::Range(1, 10000));
  app.add_option("--min-clips", o->min_clips, "clips a class needs to be learnt")->check(CLI::Range(2, 100000));
  app.add_option("--min-recordings", o->min_recordings, "distinct recordings a class needs to be learnt")->check(CLI::Range(1, 100000));
  app.add_option("--option", o->train_options, "training option KEY.PATH=VALUE (e.g. augment.pitch_probability=0, dropout=0.3); repeatable");
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
