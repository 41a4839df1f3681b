// `startle synth motion --out DIR`: writes the synthetic fear-motion demonstrations (40 per
// class from two body sizes, fixed seed) as motion clip JSON files.
#include <filesystem>
#include <memory>

#include "core/config/config_loader.hpp"
#include "models/motion/demo_synthesiser.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct SynthOptions {
  std::string out, config, only_class;
  std::uint64_t seed = 1;
  int demos = 40;
  double fps = 30;
  bool json = false;
};

int run(const SynthOptions& o) {
  using namespace startle;
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config));
  std::vector<std::string> classes = cfg.at("motion.classes").get<std::vector<std::string>>();
  if (!o.only_class.empty()) {
    if (std::find(classes.begin(), classes.end(), o.only_class) == classes.end())
      throw cli::UsageError("unknown fear class '" + o.only_class + "' (see motion.classes)");
    classes = {o.only_class};
  }
  motion::SynthOptions so;
  so.demos_per_class = o.demos;
  so.fps = o.fps;
  so.seed = o.seed;
  const auto clips = motion::synthesise_dataset(classes, so);
  std::filesystem::create_directories(o.out);
  for (const auto& c : clips) motion::write_motion_clip(std::filesystem::path(o.out) / (c.id + ".json"), c);
  cli::print_result({{"clips", clips.size()}, {"classes", classes.size()}, {"out", o.out}, {"seed", o.seed}}, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"synth", "motion", "Write synthetic fear-motion demonstrations",
                                                [](CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  app.add_option("--out", o->out, "output folder")->required();
  app.add_option("--seed", o->seed, "random seed (default 1: the shipped models' data)");
  app.add_option("--demos", o->demos, "demonstrations per class")->check(CLI::Range(1, 10000));
  app.add_option("--fps", o->fps, "frame rate of the clips")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--class", o->only_class, "only this fear class");
  app.add_option("--config", o->config, "config file")->check(CLI::ExistingFile);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
