// `startle run-trial --scenario NAME [--seed N]`: one headless trial on SimRobot with the real
// models; prints the verdict, the Eq. 2 pair scores and the stage timing table.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>

#include "core/config/config_loader.hpp"
#include "server/product/product_pipeline.hpp"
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
  // The three pictures: where each looked (trial frame, the planned view direction, and the head
  // yaw measured when it was taken) and what the detector found there.
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : rec.views) {
    nlohmann::json detections = nlohmann::json::array();
    for (std::size_t i = 0; i < v.detections.size(); ++i) {
      auto d = startle::pipeline::to_json(v.detections[i]);
      if (i < v.bearings_deg.size()) d["bearing_deg"] = v.bearings_deg[i];
      detections.push_back(std::move(d));
    }
    views.push_back({{"index", v.index},
                     {"yaw_deg", v.view_azimuth_deg},
                     {"head_yaw_deg", v.head_yaw_rad * 180 / std::numbers::pi},
                     {"width", v.width},
                     {"height", v.height},
                     {"detections", detections}});
  }
  // The arm motion: which fear class, the generated human motion and the joint trajectory sent.
  nlohmann::json motion = {{"fear_class", rec.fear_class}};
  if (rec.human_motion) {
    motion["human_fps"] = rec.human_motion->fps;
    motion["human_frames"] = rec.human_motion->frames.size();
  }
  if (rec.joint_motion && rec.joint_motion->times_s.size() >= 2) {
    const auto& t = rec.joint_motion->times_s;
    motion["joint_keys"] = t.size();
    // The usual key spacing (the median: time scaling may stretch a few intervals).
    std::vector<double> dt;
    for (std::size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
    std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
    motion["joint_period_s"] = dt[dt.size() / 2];
  }
  return {{"verdict", rec.verdict ? rec.verdict->label() : ""},
          {"state", rec.state},
          {"motion", motion},
          {"sentence", rec.sentence},
          {"sound", {{"azimuth_deg", rec.world_azimuth_deg}, {"classes", classes}}},
          {"views", views},
          {"pairs", pairs},
          {"timings_ms", rec.timings.to_json()}};
}

int run(const Options& o) {
  using namespace startle;
  auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  setup_logging(o.json ? "warn" : cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("run-trial needs robot.kind = sim");
  pipeline::EventBus bus;
  const auto rec = cli::run_scenario_trial(cfg, bus, o.scenario, o.seed, cli::OnAbort::Return);
  if (rec.state != "done") {
    // Still one JSON object: what stopped it, and whether a trial began at all (a scenario whose
    // sound is never heard ends while the module is still armed, before any trial stage).
    const nlohmann::json aborted = {{"state", rec.state}, {"trial_started", rec.abort_stage != "armed"},
                                    {"abort_stage", rec.abort_stage}, {"abort_reason", rec.abort_reason},
                                    {"verdict", ""}, {"views", nlohmann::json::array()}};
    if (!o.json) std::cerr << "startle: error: trial aborted in " << rec.abort_stage << ": " << rec.abort_reason << "\n";
    else startle::cli::print_result(aborted, true);
    return 1;
  }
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
