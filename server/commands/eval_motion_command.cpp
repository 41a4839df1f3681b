// `startle eval motion [--models DIR] [--data DIR] --json`: per fear class, held-out NLL,
// progress error, DTW realism and diversity ratios, identical generated pairs; one PNG each.
// `startle eval motion --real DIR [--seed S] [--samples N] --json` instead: realism against
// people, a classifier two-sample test of generated motions (and of the synthetic
// demonstrations, as a baseline) against the real clips in DIR.
#include <filesystem>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/util/logging.hpp"
#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/motion_eval.hpp"
#include "models/motion/motion_features.hpp"
#include "models/motion/realism_eval.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct EvalOptions {
  std::string models, data, plots = "motion_eval", config, only_class, real;
  int samples = 20;
  std::uint64_t seed = 1000;
  double temperature = 0;
  bool json = false;
};

nlohmann::json realism_json(const startle::motion::RealismReport& r, const startle::motion::RealismOptions& ro) {
  using startle::motion::kinematic_feature_names;
  nlohmann::json per_class = nlohmann::json::object();
  for (const auto& [label, l] : r.per_class) {
    nlohmann::json j = {{"n_real", l.n_real}, {"compared_with", l.compared_with}};
    if (l.scored) {
      j["c2st_accuracy"] = l.c2st_accuracy;
      j["c2st_accuracy_synthetic_baseline"] = l.c2st_accuracy_synthetic_baseline;
      j["grouped_by_subject"] = l.grouped_by_subject;
    } else {
      j["skipped"] = "fewer real clips than folds (" + std::to_string(ro.c2st.folds) + ")";
    }
    per_class[label] = j;
  }
  nlohmann::json means = nlohmann::json::object();
  const auto& names = kinematic_feature_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    means[names[i]] = {{"real", r.mean_real[i]}, {"generated", r.mean_generated[i]}, {"synthetic", r.mean_synthetic[i]}};
  return {{"c2st_accuracy", r.c2st_accuracy},
          {"c2st_accuracy_synthetic_baseline", r.c2st_accuracy_synthetic_baseline},
          {"per_class", per_class},
          {"n_real", r.n_real},
          {"n_generated", r.n_generated},
          {"n_synthetic", r.n_synthetic},
          {"n_skipped", {{"real", r.n_real_skipped}, {"generated", r.n_generated_skipped}, {"synthetic", r.n_synthetic_skipped}}},
          {"grouped_by_subject", r.grouped_by_subject},
          {"features", names},
          {"feature_means", means},
          {"test", {{"folds", ro.c2st.folds}, {"repeats", ro.c2st.repeats}, {"l2", ro.c2st.l2}, {"seed", ro.seed},
                    {"window_s", ro.features.window_s}, {"fps", ro.features.fps}, {"smooth_sigma_s", ro.features.smooth_sigma_s},
                    {"onset_fraction", ro.features.onset_fraction}, {"samples_per_class", ro.samples_per_class}}}};
}

int run(const EvalOptions& o) {
  using namespace startle;
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config));
  setup_logging(cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  const std::filesystem::path models = o.models.empty() ? cfg.at("motion.models_dir").get<std::string>() : o.models;
  const auto gen = motion::MotionGenerator::load(models);
  std::vector<std::string> classes = gen.fear_classes();
  if (!o.only_class.empty()) {
    gen.network(o.only_class);  // throws for an unknown class
    classes = {o.only_class};
  }
  if (!o.real.empty()) {
    // The product's sampling (server/product/product_pipeline.cpp builds the same options from the
    // same keys), so the motions judged are the ones the robot would perform.
    motion::RealismOptions ro;
    ro.samples_per_class = o.samples;
    ro.seed = o.seed;
    ro.sample.temperature = o.temperature > 0 ? o.temperature : cfg.at("motion.temperature").get<double>();
    ro.sample.max_seconds = cfg.at("motion.max_seconds").get<double>();
    ro.sample.output_fps = cfg.at("motion.output_fps").get<double>();
    const auto real = motion::read_motion_dir(o.real);
    // Today's synthetic demonstrations: the default training set (`startle synth motion`, seed 1).
    const auto synthetic = motion::synthesise_dataset(classes, motion::SynthOptions{});
    const auto report = motion::evaluate_realism(gen, classes, real, synthetic, ro);
    spdlog::info("C2ST vs {} real clips: generated {:.3f} ({} motions), synthetic baseline {:.3f} ({} demos)", report.n_real,
                 report.c2st_accuracy, report.n_generated, report.c2st_accuracy_synthetic_baseline, report.n_synthetic);
    cli::print_result(realism_json(report, ro), o.json);
    return 0;
  }
  std::vector<motion::MotionClip> clips;
  if (o.data.empty()) {
    // The default training data: `startle synth motion` with its default seed, regenerated.
    clips = motion::synthesise_dataset(classes, motion::SynthOptions{});
  } else {
    clips = motion::read_motion_dir(o.data);
  }
  motion::MotionEvalOptions eo;
  eo.samples = o.samples;
  eo.plot_dir = o.plots;
  eo.sample.temperature = o.temperature > 0 ? o.temperature : cfg.at("motion.temperature").get<double>();
  eo.sample.max_seconds = cfg.at("motion.max_seconds").get<double>();
  nlohmann::json result = {{"classes", nlohmann::json::object()}};
  for (const auto& name : classes) {
    const auto r = motion::evaluate_motion_class(gen, name, clips, eo);
    spdlog::info("{}: {} held-out demos; DTW generated→real {:.4f}, real→real {:.4f}; pairwise generated {:.4f}, real {:.4f}; plot {}",
                 name, r.heldout, r.realism_generated, r.realism_real, r.diversity_generated, r.diversity_real,
                 r.plot.string());
    result["classes"][name] = {{"nll", r.nll}, {"progress_error", r.progress_error}, {"realism_ratio", r.realism_ratio},
                               {"diversity_ratio", r.diversity_ratio}, {"identical_pairs", r.identical_pairs}};
  }
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "motion", "Evaluate the fear-motion generator",
                                                [](CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  app.add_option("--models", o->models, "folder of <class>.motion networks (default: motion.models_dir)");
  auto* data = app.add_option("--data", o->data, "folder of motion clips (default: the synthetic set, seed 1)")->check(CLI::ExistingDirectory);
  app.add_option("--real", o->real, "folder of real motion clips: report the C2ST realism against them instead")
      ->check(CLI::ExistingDirectory)
      ->excludes(data);
  app.add_option("--seed", o->seed, "with --real: generated motion i uses seed S + i; the test's subsampling and folds use S");
  app.add_option("--plots", o->plots, "folder for motion_<class>.png");
  app.add_option("--samples", o->samples, "generated motions per class")->check(CLI::Range(2, 1000));
  app.add_option("--temperature", o->temperature, "sampling temperature (default: motion.temperature)")->check(CLI::Range(0.05, 5.0));
  app.add_option("--class", o->only_class, "only this fear class");
  app.add_option("--config", o->config, "config file")->check(CLI::ExistingFile);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
