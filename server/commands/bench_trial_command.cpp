// `startle bench trial [--n 20]`: repeated SimRobot trials over the default scenarios; medians
// of sound onset -> first motor command and of the compute on the path to the verdict
// (StageTimings::verdict_compute_ms: simulated motion/capture/audio delays excluded).
#include <algorithm>
#include <iostream>
#include <memory>
#include <thread>

#include "core/config/config_loader.hpp"
#include "core/pipeline/product_pipeline.hpp"
#include "core/util/logging.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct Options {
  int n = 20;
  std::string scenario;
  std::string config;
  std::vector<std::string> overrides;
  bool json = false;
};

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const auto m = v.size() / 2;
  return v.size() % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
}

int run(const Options& o) {
  using namespace startle;
  if (o.n < 1 || o.n > 1000) throw cli::UsageError("--n must be 1..1000");
  auto overrides = o.overrides;
  overrides.insert(overrides.begin(), "sim.speech_blocks=false");  // speech length is not measured here
  auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), overrides);
  setup_logging("warn", cfg.at("log.file").get<std::string>());
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("bench trial needs robot.kind = sim");
  pipeline::EventBus bus;
  auto product = pipeline::build_fear_module(cfg, bus);
  std::vector<pipeline::Scenario> scenarios;
  if (!o.scenario.empty()) scenarios.push_back(pipeline::find_scenario(product->scenario_dir(), o.scenario));
  else scenarios = product->scenarios();
  if (scenarios.empty()) throw std::runtime_error("no scenarios");
  std::vector<double> first_command, verdict_compute;
  int aborted = 0;
  for (int i = 0; i < o.n; ++i) {
    const auto& s = scenarios[static_cast<std::size_t>(i) % scenarios.size()];
    const auto id = product->start_scenario(s, static_cast<std::uint64_t>(i + 1));
    const auto rec = product->fear().wait_for(id, 120);
    if (!rec || rec->state != "done") {
      ++aborted;
      std::cerr << "trial " << i << " (" << s.name << ") " << (rec ? "aborted: " + rec->abort_reason : "timed out") << "\n";
    } else {
      first_command.push_back(rec->timings.onset_to_first_command_ms);
      verdict_compute.push_back(rec->timings.verdict_compute_ms);
      if (!o.json)
        std::cout << s.name << ": first command " << rec->timings.onset_to_first_command_ms << " ms, verdict compute "
                  << rec->timings.verdict_compute_ms << " ms, verdict " << rec->verdict->label() << "\n";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the room fall quiet
  }
  product->fear().shutdown();
  if (first_command.empty()) throw std::runtime_error("every trial failed");
  if (aborted) std::cerr << aborted << " of " << o.n << " trials did not complete\n";
  cli::print_result({{"onset_to_first_command_ms_median", median(first_command)},
                     {"onset_to_verdict_compute_ms_median", median(verdict_compute)}},
                    o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"bench", "trial", "Latency of SimRobot trials (medians)", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--n", o->n, "number of trials (default 20)");
  app.add_option("--scenario", o->scenario, "only this scenario (default: cycle through all)");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
