// `startle eval motion [--models DIR] [--data DIR] --json`: per fear class, held-out NLL,
// progress error, DTW realism and diversity ratios, identical generated pairs; one PNG each.
#include <filesystem>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/util/logging.hpp"
#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/motion_eval.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct EvalOptions {
  std::string models, data, plots = "motion_eval", config, only_class;
  int samples = 20;
  double temperature = 0;
  bool json = false;
};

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
  app.add_option("--data", o->data, "folder of motion clips (default: the synthetic set, seed 1)")->check(CLI::ExistingDirectory);
  app.add_option("--plots", o->plots, "folder for motion_<class>.png");
  app.add_option("--samples", o->samples, "generated motions per class")->check(CLI::Range(2, 1000));
  app.add_option("--temperature", o->temperature, "sampling temperature (default: motion.temperature)")->check(CLI::Range(0.05, 5.0));
  app.add_option("--class", o->only_class, "only this fear class");
  app.add_option("--config", o->config, "config file")->check(CLI::ExistingFile);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
