// `startle bench motion --json`: time to sample + post-process one fear motion, normalised
// to a 5 s motion; median over repeated runs (different seeds, all classes in turn).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/util/logging.hpp"
#include "models/motion/motion_generator.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct BenchOptions {
  std::string models, config;
  int runs = 35;
  bool json = false;
};

int run(const BenchOptions& o) {
  using namespace startle;
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config));
  setup_logging(cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  const std::filesystem::path models = o.models.empty() ? cfg.at("motion.models_dir").get<std::string>() : o.models;
  const auto gen = motion::MotionGenerator::load(models);
  motion::SampleOptions so;
  so.temperature = cfg.at("motion.temperature").get<double>();
  so.max_seconds = cfg.at("motion.max_seconds").get<double>();
  so.output_fps = cfg.at("motion.output_fps").get<double>();
  const auto& classes = gen.fear_classes();
  gen.sample(classes.front(), 0, so);  // warm-up
  std::vector<double> per_5s;
  double total_s = 0;
  for (int i = 0; i < o.runs; ++i) {
    const auto& name = classes[static_cast<std::size_t>(i) % classes.size()];
    const auto t0 = std::chrono::steady_clock::now();
    const auto s = gen.sample(name, static_cast<std::uint64_t>(i + 1), so);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double duration = (s.frames.size() - 1) / s.fps;
    total_s += duration;
    if (duration > 0) per_5s.push_back(ms * 5.0 / duration);
  }
  if (per_5s.empty()) throw std::runtime_error("bench: no motion had a positive duration");
  std::nth_element(per_5s.begin(), per_5s.begin() + per_5s.size() / 2, per_5s.end());
  const double median = per_5s[per_5s.size() / 2];
  spdlog::info("{} runs over {} classes, mean motion {:.2f} s", o.runs, classes.size(), total_s / o.runs);
  cli::print_result({{"ms_per_5s_motion_median", median}}, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"bench", "motion", "Benchmark fear-motion sampling + post-processing",
                                                [](CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  app.add_option("--models", o->models, "folder of <class>.motion networks (default: motion.models_dir)");
  app.add_option("--runs", o->runs, "repetitions")->check(CLI::Range(1, 100000));
  app.add_option("--config", o->config, "config file")->check(CLI::ExistingFile);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
