#include "server/cli/scenario_trial.hpp"

#include <stdexcept>

#include "server/product/product_pipeline.hpp"

namespace startle::cli {

pipeline::TrialRecord run_scenario_trial(const config::Config& cfg, pipeline::EventBus& bus, const std::string& scenario,
                                         std::uint64_t seed, OnAbort on_abort) {
  auto product = pipeline::build_fear_module(cfg, bus);
  const auto id = product->start_scenario(pipeline::find_scenario(product->scenario_dir(), scenario), seed);
  const double timeout = cfg.at("pipeline.trial_timeout_s").get<double>() + cfg.at("pipeline.scenario_onset_timeout_s").get<double>() + 10;
  const auto rec = product->fear().wait_for(id, timeout);
  product->fear().shutdown();
  bus.flush();
  if (!rec) throw std::runtime_error("trial " + id + " did not finish within " + std::to_string(timeout) + " s");
  if (rec->state != "done" && on_abort == OnAbort::Throw) throw std::runtime_error("trial aborted in " + rec->abort_stage + ": " + rec->abort_reason);
  return *rec;
}

}  // namespace startle::cli
