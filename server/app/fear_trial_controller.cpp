#include "server/app/fear_trial_controller.hpp"

#include <spdlog/spdlog.h>

#include "core/audio/audio_error.hpp"
#include "core/audio/audio_io.hpp"
#include "core/config/config_error.hpp"
#include "core/pipeline/live_camera.hpp"
#include "server/product/product_pipeline.hpp"
#include "core/robot/robot.hpp"

namespace startle::server {
using nlohmann::json;
using Kind = ControlError::Kind;

FearTrialController::FearTrialController(const config::Config& cfg, pipeline::EventBus& bus)
    : pipeline_(pipeline::build_fear_module(cfg, bus)),
      bus_(bus),
      live_fps_(cfg.at("video.live_fps").get<double>()),
      sensitivity_(cfg.at("audio.sensitivity").get<double>()) {
  upload_limits_.max_seconds = cfg.at("server.max_upload_audio_s").get<double>();
}

FearTrialController::~FearTrialController() {
  try {
    shutdown();
  } catch (const std::exception& e) {
    spdlog::error("fear module shutdown: {}", e.what());
  }
}

template <class F>
auto FearTrialController::guarded(F&& f) -> decltype(f()) {
  if (shut_down_) throw ControlError(Kind::unavailable, "the fear module is shut down");
  try {
    return f();
  } catch (const ControlError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ControlError(Kind::invalid, e.what());
  } catch (const config::ConfigError& e) {
    throw ControlError(Kind::invalid, e.what());
  } catch (const audio::AudioError& e) {
    throw ControlError(Kind::invalid, e.what());
  } catch (const robot::RobotError& e) {
    throw ControlError(Kind::unavailable, std::string("robot: ") + e.what());
  } catch (const std::logic_error& e) {
    // FearModule's refusals: a trial is running (busy), or it cannot do this at all here.
    const std::string what = e.what();
    if (what.find("already running") != std::string::npos) throw ControlError(Kind::busy, what);
    if (what.find("not started") != std::string::npos) throw ControlError(Kind::unavailable, what);
    throw ControlError(Kind::invalid, what);
  }
}

void FearTrialController::require_idle() const {
  const auto trial = pipeline_->fear().current_trial();
  if (!trial.empty()) throw ControlError(Kind::busy, "a trial is running (" + trial + ")");
}

std::uint64_t FearTrialController::seed_for(const RunOptions& o) { return o.seed ? *o.seed : pipeline::random_seed(); }

json FearTrialController::state() const {
  auto& fear = pipeline_->fear();
  const auto policy = fear.fear_class_policy();
  const char* mode = policy.mode == pipeline::FearClassPolicy::Mode::Fixed      ? "fixed"
                     : policy.mode == pipeline::FearClassPolicy::Mode::PerSound ? "per_sound"
                                                                                 : "random";
  const auto trial = fear.current_trial();
  return {{"state", pipeline::state_name(fear.state())},
          {"armed", fear.armed()},
          {"trial", trial.empty() ? json(nullptr) : json(trial)},
          {"robot", pipeline_->robot().kind()},
          {"fear_class_mode", mode},
          {"fixed_class", policy.fixed},
          {"per_sound", policy.per_sound},
          {"sensitivity", sensitivity_.load()},
          {"shut_down", shut_down_.load()}};
}

std::vector<std::string> FearTrialController::fear_classes() const { return pipeline_->fear_classes(); }
std::vector<std::string> FearTrialController::sound_classes() const { return pipeline_->sound_classes(); }
std::vector<std::string> FearTrialController::detector_objects() const { return pipeline_->detector_objects(); }

std::string FearTrialController::run_scenario(const std::filesystem::path& scenario_file, const RunOptions& options) {
  return guarded([&] {
    std::lock_guard lock(start_mutex_);
    require_idle();
    if (!pipeline_->sim())
      throw ControlError(Kind::invalid, "scenarios need the simulated robot (robot.kind = sim); use /api/trigger on NAO");
    const auto scenario = pipeline::load_scenario(scenario_file);
    return pipeline_->start_scenario(scenario, seed_for(options));
  });
}

std::string FearTrialController::trigger(const TriggerRequest& request) {
  return guarded([&] {
    const audio::AudioClip clip = audio::decode_upload(request.sound_bytes, upload_limits_);
    std::optional<pipeline::Scenario> scene;
    if (!request.scene_scenario.empty()) scene = pipeline::load_scenario(request.scene_scenario);
    std::lock_guard lock(start_mutex_);
    require_idle();
    const double max_seconds = scene ? scene->max_seconds : 4.0;
    return pipeline_->trigger(clip, request.azimuth_deg, request.elevation_deg, scene ? &*scene : nullptr,
                              seed_for(request.options), max_seconds);
  });
}

void FearTrialController::arm() {
  guarded([&] { pipeline_->fear().arm(); });
}

void FearTrialController::disarm() {
  guarded([&] { pipeline_->fear().disarm(); });
}

void FearTrialController::stop(const std::string& reason) {
  // FearModule records its own reason ("operator stop"); the caller's goes to the log.
  guarded([&] {
    spdlog::info("operator stop: {}", reason);
    pipeline_->fear().stop();
  });
}

void FearTrialController::estop() {
  guarded([&] { pipeline_->fear().estop(); });
}

void FearTrialController::set_fear_class_mode(const FearClassMode& mode) {
  guarded([&] {
    pipeline::FearClassPolicy p = pipeline_->fear().fear_class_policy();  // keeps the configured fallback
    p.mode = pipeline::fear_class_mode_from_string(mode.mode);
    p.fixed = mode.fixed_class;
    p.per_sound = mode.per_sound;
    pipeline_->fear().set_fear_class_policy(std::move(p));
  });
}

void FearTrialController::set_sensitivity(double value) {
  guarded([&] {
    pipeline_->fear().set_sensitivity(value);
    sensitivity_ = value;
  });
}

void FearTrialController::start_live_feed(std::function<bool()> wanted) {
  std::lock_guard lock(live_mutex_);
  if (live_ || shut_down_) return;
  live_ = std::make_unique<pipeline::LiveCamera>(pipeline_->fear().robot(), bus_, live_fps_, std::move(wanted));
}

void FearTrialController::shutdown() {
  if (shut_down_.exchange(true)) return;
  {
    std::lock_guard lock(live_mutex_);
    if (live_) live_->stop();
  }
  pipeline_->fear().shutdown();  // aborts a running trial ("shutdown"), publishing its events
}

}  // namespace startle::server
