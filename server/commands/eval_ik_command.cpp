// `startle eval ik`: FK fixture error, IK∘FK round trip and retargeting of random human arm
// poses (limits, self-collisions, direction error); see core/kinematics/ik_evaluation.hpp.
#include <iostream>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/kinematics/ik_evaluation.hpp"
#include "core/kinematics/kinematics_config.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct EvalIkOptions {
  std::size_t n = 10000;
  std::uint64_t seed = 1;
  std::string config;
  std::vector<std::string> overrides;
  bool json = false;
};

int run(const EvalIkOptions& o) {
  using namespace startle;
  if (o.n < 1 || o.n > 10'000'000) throw cli::UsageError("--n must be between 1 and 10000000");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const kinematics::KinematicsSettings settings = kinematics::kinematics_settings_from_config(cfg);
  const kinematics::IkEvaluation ev = kinematics::evaluate_ik(settings.model, settings.retarget, o.n, o.seed);
  std::cerr << "eval ik: model '" << settings.model.name() << "', n=" << o.n << ", seed=" << o.seed
            << "; round-trip max joint error " << ev.roundtrip_max_joint_err_rad << " rad; human poses: "
            << ev.reachable << " reachable, " << ev.unreachable << " unreachable (max error "
            << ev.unreachable_max_dir_err_deg << " deg, mean " << ev.unreachable_mean_dir_err_deg << " deg)\n";
  cli::print_result({{"fk_fixture_max_err_mm", ev.fk_fixture_max_err_mm},
                     {"roundtrip_max_dir_err_deg", ev.roundtrip_max_dir_err_deg},
                     {"limit_violations", ev.limit_violations},
                     {"self_collisions", ev.self_collisions},
                     {"reachable_max_dir_err_deg", ev.reachable_max_dir_err_deg}},
                    o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "ik", "Evaluate NAO arm FK/IK/retargeting", [](CLI::App& app) {
  auto o = std::make_shared<EvalIkOptions>();
  app.add_option("--n", o->n, "random configurations and human poses (default 10000)");
  app.add_option("--seed", o->seed, "random seed (default 1)");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
