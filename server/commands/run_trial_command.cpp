// `startle run-trial --scenario NAME [--seed N]`: one headless trial on SimRobot with the real
// models; prints the verdict, the Eq. 2 pair scores and the stage timing table.
#include <cmath>
#include <iostream>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/pipeline/product_pipeline.hpp"
#include "core/util/logging.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"
#include "server/cli/scenario_trial.hpp"

namespace {

struct Options {
  std::string scenario;
  std::uint64_t seed = 1;
  std::string config;
  std::vector<std::string> overrides;
  bool json = false;
};

nlohmann::json result_json(const startle::pipeline::TrialRecord& rec) {
  nlohmann::json classes = nlohmann::json::array();
  for (const auto& [name, p] : rec.ranked_classes()) classes.push_back({{"name", name}, {"p", p}});
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : rec.pairs) pairs.push_back({{"sound", p.sound}, {"object", p.instance}, {"score", p.score}});
  return {{"verdict", rec.verdict ? rec.verdict->label() : ""},
          {"sentence", rec.sentence},
          {"sound", {{"azimuth_deg", rec.world_azimuth_deg}, {"classes", classes}}},
          {"pairs", pairs},
          {"timings_ms", rec.timings.to_json()}};
}

int run(const Options& o) {
  using namespace startle;
  auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  setup_logging(o.json ? "warn" : cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("run-trial needs robot.kind = sim");
  pipeline::EventBus bus;
  const auto rec = cli::run_scenario_trial(cfg, bus, o.scenario, o.seed);
  const auto result = result_json(rec);
  if (!o.json) {
    std::cout << "scenario " << rec.scenario << " (expected: " << rec.expected_verdict << ")\n"
              << "verdict: " << result["verdict"].get<std::string>() << "  \"" << rec.sentence << "\"\n"
              << "sound: azimuth " << rec.world_azimuth_deg << " deg (true " << rec.true_azimuth_deg.value_or(std::nan("")) << ")";
    if (!rec.ranked_classes().empty())
      std::cout << ", " << rec.ranked_classes().front().first << " p=" << rec.ranked_classes().front().second;
    std::cout << "\npairs (Eq. 2):\n";
    for (const auto& p : rec.pairs)
      std::cout << "  " << p.instance << " / " << p.sound << ": " << p.sound_probability << " x " << p.confidence << " x (1 - "
                << p.distance << ") = " << p.score << "\n";
    std::cout << "timings (ms):\n";
    const auto timings = rec.timings.to_json();
    for (const auto& [k, v] : timings.items()) std::cout << "  " << k << ": " << v.dump() << "\n";
  }
  startle::cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"", "run-trial", "Run one headless trial of a scenario on SimRobot",
                                                [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--scenario", o->scenario, "scenario name (config/scenarios) or file")->required();
  app.add_option("--seed", o->seed, "seed of the motion and the simulation");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
