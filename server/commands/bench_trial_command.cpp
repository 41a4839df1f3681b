// `startle bench trial [--n 20] [--baseline-set KEY=VALUE ...]`: repeated SimRobot trials over the
// shipped scenarios, built by the product's builder from the config. Medians of sound onset ->
// first motor command, onset -> verdict (robot clock, every delay included), and of the compute
// on the path to the verdict; the share of trials whose verdict is the scenario's expected one.
// With --baseline-set a second pipeline (the same config plus those overrides) runs in the same
// process, trial for trial alternating with the first, and the JSON gives both and their ratios.
#include <iostream>
#include <memory>
#include <thread>

#include "core/config/config_loader.hpp"
#include "core/util/logging.hpp"
#include "core/util/percentile.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"
#include "server/product/product_pipeline.hpp"

namespace {

struct Options {
  int n = 20;
  std::string scenario;
  std::string config;
  std::vector<std::string> overrides, baseline_overrides;
  bool json = false;
};

struct Tally {
  std::vector<double> first_command, verdict, verdict_compute;
  int trials = 0, completed = 0, expected = 0, correct = 0, early = 0;

  void add(const startle::pipeline::Scenario& s, const std::optional<startle::pipeline::TrialRecord>& rec) {
    ++trials;
    if (!rec || rec->state != "done") return;
    ++completed;
    first_command.push_back(rec->timings.onset_to_first_command_ms);
    verdict.push_back(rec->timings.onset_to_verdict_ms);
    verdict_compute.push_back(rec->timings.verdict_compute_ms);
    early += rec->early_decision ? 1 : 0;
    if (!s.expected_verdict.empty()) {
      ++expected;
      correct += rec->verdict && rec->verdict->label() == s.expected_verdict ? 1 : 0;
    }
  }
  nlohmann::json to_json() const {
    using startle::interpolated_percentile;
    const double median_first = interpolated_percentile(first_command, 0.5);
    return {{"trials", trials},
            {"completed", completed},
            {"onset_to_first_command_ms", median_first},
            {"onset_to_first_command_ms_median", median_first},
            {"onset_to_verdict_ms", interpolated_percentile(verdict, 0.5)},
            {"onset_to_verdict_ms_p90", interpolated_percentile(verdict, 0.9)},
            {"onset_to_verdict_compute_ms_median", interpolated_percentile(verdict_compute, 0.5)},
            {"verdict_accuracy", expected ? static_cast<double>(correct) / expected : -1.0},
            {"early_decision_share", completed ? static_cast<double>(early) / completed : 0.0}};
  }
};

struct Arm {
  std::string name;
  std::unique_ptr<startle::pipeline::EventBus> bus = std::make_unique<startle::pipeline::EventBus>();
  std::unique_ptr<startle::pipeline::FearPipeline> product;
  Tally tally;
};

Arm build_arm(const std::string& name, const Options& o, std::vector<std::string> extra) {
  using namespace startle;
  auto overrides = o.overrides;
  overrides.insert(overrides.begin(), "sim.speech_blocks=false");  // speech length is not measured here
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), overrides);
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("bench trial needs robot.kind = sim");
  setup_logging("warn", cfg.at("log.file").get<std::string>());
  Arm arm;
  arm.name = name;
  arm.product = pipeline::build_fear_module(cfg, *arm.bus);
  return arm;
}

int run(const Options& o) {
  using namespace startle;
  if (o.n < 1 || o.n > 1000) throw cli::UsageError("--n must be 1..1000");
  std::vector<Arm> arms;
  arms.push_back(build_arm("config", o, {}));
  if (!o.baseline_overrides.empty()) arms.push_back(build_arm("baseline", o, o.baseline_overrides));
  std::vector<pipeline::Scenario> scenarios;
  if (!o.scenario.empty()) scenarios.push_back(pipeline::find_scenario(arms[0].product->scenario_dir(), o.scenario));
  else scenarios = arms[0].product->scenarios();
  if (scenarios.empty()) throw std::runtime_error("no scenarios");
  for (int i = 0; i < o.n; ++i) {
    const auto& s = scenarios[static_cast<std::size_t>(i) % scenarios.size()];
    for (auto& arm : arms) {  // the same scenario and seed on each pipeline, one after the other
      const auto id = arm.product->start_scenario(s, static_cast<std::uint64_t>(i + 1));
      const auto rec = arm.product->fear().wait_for(id, 120);
      arm.tally.add(s, rec);
      if (!rec || rec->state != "done")
        std::cerr << arm.name << " trial " << i << " (" << s.name << ") "
                  << (rec ? "aborted: " + rec->abort_reason : "timed out") << "\n";
      else if (!o.json)
        std::cout << arm.name << " " << s.name << ": first command " << rec->timings.onset_to_first_command_ms
                  << " ms, verdict after " << rec->timings.onset_to_verdict_ms << " ms" << (rec->early_decision ? " (early)" : "")
                  << ", verdict compute " << rec->timings.verdict_compute_ms << " ms, verdict " << rec->verdict->label() << "\n";
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the room fall quiet
    }
  }
  for (auto& arm : arms) arm.product->fear().shutdown();
  if (arms[0].tally.completed == 0) throw std::runtime_error("every trial failed");
  nlohmann::json out = arms[0].tally.to_json();
  if (arms.size() > 1) {
    const auto b = arms[1].tally.to_json();
    out["baseline"] = b;
    out["baseline_overrides"] = o.baseline_overrides;
    auto ratio = [](double a, double z) { return z > 0 ? a / z : -1.0; };
    out["onset_to_verdict_ratio"] = ratio(out["onset_to_verdict_ms"], b["onset_to_verdict_ms"]);
    out["onset_to_first_command_ratio"] = ratio(out["onset_to_first_command_ms"], b["onset_to_first_command_ms"]);
  }
  cli::print_result(out, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"bench", "trial", "Latency and verdicts of SimRobot trials (medians)", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--n", o->n, "number of trials (default 20)");
  app.add_option("--scenario", o->scenario, "only this scenario (default: cycle through all)");
  startle::cli::add_config_options(app, o->config, o->overrides);
  app.add_option("--baseline-set", o->baseline_overrides,
                 "also run a baseline pipeline with these overrides (KEY.PATH=VALUE, repeatable), alternating trials; "
                 "reports both and their ratios");
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
