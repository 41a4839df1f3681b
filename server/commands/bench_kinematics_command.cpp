// `startle bench kinematics`: wall time of retargeting (frame mapping, Eq. 1, IK, collisions,
// smoothing, resampling, velocity timing) a synthetic 5 s, 30 fps startle motion; median.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/kinematics/arm_retargeter.hpp"
#include "core/kinematics/kinematics_config.hpp"
#include "core/kinematics/synthetic_motion.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct BenchOptions {
  int repeats = 50;
  std::uint64_t seed = 1;
  std::string config;
  std::vector<std::string> overrides;
  bool json = false;
};

constexpr double kDurationS = 5.0, kFps = 30.0;

int run(const BenchOptions& o) {
  using namespace startle;
  if (o.repeats < 1 || o.repeats > 100000) throw cli::UsageError("--repeats must be between 1 and 100000");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const kinematics::KinematicsSettings settings = kinematics::kinematics_settings_from_config(cfg);
  const kinematics::ArmRetargeter retargeter(settings.model, settings.retarget);
  std::vector<double> ms;
  kinematics::RetargetReport report;
  std::size_t samples = 0;
  for (int r = 0; r < o.repeats; ++r) {
    // A different motion each repeat (seeded), generated outside the timed region.
    const auto frames = kinematics::synthetic_startle_motion(kDurationS, kFps, o.seed + static_cast<std::uint64_t>(r));
    const auto t0 = std::chrono::steady_clock::now();
    const auto tr = retargeter.retarget(frames, kFps, settings.control_period_s, report);
    const auto t1 = std::chrono::steady_clock::now();
    samples = tr.frame_count();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  const double median = ms.size() % 2 ? ms[ms.size() / 2] : 0.5 * (ms[ms.size() / 2 - 1] + ms[ms.size() / 2]);
  std::cerr << "bench kinematics: " << o.repeats << " repeats, min " << ms.front() << " ms, max " << ms.back()
            << " ms; last run: " << samples << " samples, slowdown " << report.slowdown << ", "
            << report.unreachable_frames << " unreachable frames\n";
  cli::print_result({{"ms_per_5s_trajectory_median", median}}, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"bench", "kinematics", "Benchmark retargeting a 5 s motion", [](CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  app.add_option("--repeats", o->repeats, "timed runs (default 50)");
  app.add_option("--seed", o->seed, "seed of the synthetic motions (default 1)");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
