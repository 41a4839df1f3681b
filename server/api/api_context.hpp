// Everything the REST routes work with, owned by the ServerApp: the store, auth, streams, the
// scenario library, the trial controller (absent when the fear module could not be built), the live
// config and the active study session.
#pragma once
#include <chrono>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "core/config/config_loader.hpp"
#include "core/store/store.hpp"
#include "server/api/armed_memory.hpp"
#include "server/api/estop_latch.hpp"
#include "server/api/operator_auth.hpp"
#include "server/api/scenario_library.hpp"
#include "server/api/trial_controller.hpp"
#include "server/http/router.hpp"
#include "server/ws/stream_hub.hpp"

namespace startle::server {

// The config as running, plus updates saved to <data_dir>/config.json (applied at next start).
class ConfigState {
 public:
  ConfigState(config::Config current, std::filesystem::path saved_file)
      : current_(std::move(current)), saved_file_(std::move(saved_file)) {}
  nlohmann::json redacted() const;  // the operator token is never sent back
  // What the server actually listens on (a --port/--bind override, or the port 0 picked).
  void set_listening(const std::string& bind, unsigned short port);
  // Deep-merges `patch` into the saved document, validates the result, saves it; throws
  // HttpError 400/422 on an invalid update.
  nlohmann::json update(const nlohmann::json& patch);
  const std::filesystem::path& saved_file() const { return saved_file_; }

 private:
  mutable std::mutex mutex_;
  config::Config current_;
  std::filesystem::path saved_file_;
};

// Trials started while a session is active belong to it.
class ActiveSession {
 public:
  std::string get() const {
    std::lock_guard lock(mutex_);
    return id_;
  }
  void set(std::string id) {
    std::lock_guard lock(mutex_);
    id_ = std::move(id);
  }

 private:
  mutable std::mutex mutex_;
  std::string id_;
};

struct ApiContext {
  store::Store& store;
  OperatorAuth& auth;
  StreamHub& hub;
  ScenarioLibrary& scenarios;
  TrialController* controller;  // nullptr: control routes answer 503
  ConfigState& config;
  ActiveSession& session;
  EstopLatch& estop;  // latched: run, trigger and arm answer 423 until POST /api/control/reset
  ArmedMemory& armed_memory;
  nlohmann::json openapi;
  std::string controller_missing;  // why there is no controller (the 503's detail)
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
};

void add_system_routes(Router& r, ApiContext& ctx);    // health, state, openapi, auth, config, clients, /ws
void add_scenario_routes(Router& r, ApiContext& ctx);  // scenario library, run, trigger
void add_control_routes(Router& r, ApiContext& ctx);   // arm/disarm/stop/estop/reset, fear class, sensitivity
void add_trial_routes(Router& r, ApiContext& ctx);     // trials, media
void add_session_routes(Router& r, ApiContext& ctx);   // study sessions, surveys
inline void add_api_routes(Router& r, ApiContext& ctx) {
  add_system_routes(r, ctx);
  add_scenario_routes(r, ctx);
  add_control_routes(r, ctx);
  add_trial_routes(r, ctx);
  add_session_routes(r, ctx);
}

// A control action by name, shared by REST and /ws control messages (the caller checked the
// token). Throws HttpError.
nlohmann::json perform_control(ApiContext& ctx, const nlohmann::json& message);

// Starts something that moves the robot (`start` returns the trial id) unless the E-STOP is
// latched (HttpError 423). An E-STOP that lands while the start is under way still wins: the
// latch is set before the controller's estop() runs, so a trial that got past the first check
// either is aborted by that estop() or sees the latch here and is stopped (and the caller gets 423).
template <class F>
auto start_unless_latched(ApiContext& ctx, const std::string& action, F&& start) -> decltype(start()) {
  ctx.estop.require_released(action);
  auto result = start();
  if (ctx.estop.latched()) {
    if (ctx.controller) ctx.controller->estop();
    ctx.estop.require_released(action);
  }
  return result;
}

// The controller, or HttpError 503 when the fear module is not wired in.
TrialController& controller_of(ApiContext& ctx);
// Runs a controller call, mapping ControlError to 400/409/503.
template <class F>
auto call_controller(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ControlError& e) {
    const auto status = e.kind == ControlError::Kind::busy          ? http::status::conflict
                        : e.kind == ControlError::Kind::unavailable ? http::status::service_unavailable
                                                                    : http::status::bad_request;
    throw HttpError(status, e.what());
  }
}

}  // namespace startle::server
