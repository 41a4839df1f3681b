// Routes about the server itself: health, state, the OpenAPI document, token check, config, the
// robot model, connected stream clients, and the /ws endpoint's plain-HTTP answer.
#include <fstream>
#include <sstream>

#include "core/config/config_error.hpp"
#include "core/config/redacted.hpp"
#include "server/api/api_context.hpp"
#include "server/api/request_body.hpp"

namespace startle::server {
using nlohmann::json;
namespace fs = std::filesystem;

json ConfigState::redacted() const {
  std::lock_guard lock(mutex_);
  return config::redacted(current_.root);
}

void ConfigState::set_listening(const std::string& bind, unsigned short port) {
  std::lock_guard lock(mutex_);
  current_.root["server"]["bind"] = bind;
  current_.root["server"]["port"] = port;
}

json ConfigState::update(const json& patch) {
  std::lock_guard lock(mutex_);
  json saved = json::object();
  if (std::ifstream in(saved_file_); in) {
    std::stringstream ss;
    ss << in.rdbuf();
    saved = json::parse(ss.str(), nullptr, false);
    if (saved.is_discarded() || !saved.is_object()) saved = json::object();
  }
  saved.merge_patch(patch);
  json document = json::object();
  if (!current_.file.empty()) {
    std::ifstream in(current_.file);
    std::stringstream ss;
    ss << in.rdbuf();
    document = json::parse(ss.str(), nullptr, false);
    if (document.is_discarded()) document = json::object();
  }
  document.merge_patch(saved);
  config::Config validated;
  try {
    validated = config::validate_config(document, "config update",
                                        current_.file.empty() ? config::default_config_path().parent_path()
                                                              : current_.file.parent_path());
  } catch (const config::ConfigError& e) {
    throw HttpError(http::status::unprocessable_entity, "invalid config", e.what());
  }
  fs::create_directories(saved_file_.parent_path());
  const fs::path tmp = saved_file_.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << saved.dump(2) << "\n";
    if (!out) throw HttpError(http::status::internal_server_error, "cannot save the config");
  }
  fs::rename(tmp, saved_file_);
  return saved;
}

void add_system_routes(Router& r, ApiContext& ctx) {
  using V = http::verb;
  r.add(V::get, "/api/health", [&ctx](const Request& req, const RouteMatch&) {
    const double up = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.started).count();
    return json_response(req, http::status::ok,
                         {{"status", "ok"}, {"version", STARTLE_VERSION}, {"uptime_s", up},
                          {"store_schema", ctx.store.schema_version()}, {"controller", ctx.controller != nullptr}});
  });

  r.add(V::get, "/api/openapi.json", [&ctx](const Request& req, const RouteMatch&) {
    return json_response(req, http::status::ok, ctx.openapi);
  });

  r.add(V::get, "/api/auth", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    return json_response(req, http::status::ok, {{"ok", true}});
  });

  r.add(V::get, "/api/state", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    json controller = nullptr;
    if (ctx.controller) controller = ctx.controller->state();
    const auto active = ctx.session.get();
    return json_response(req, http::status::ok,
                         {{"controller", controller},
                          {"active_session", active.empty() ? json(nullptr) : json(active)},
                          {"clients", ctx.hub.client_count()},
                          {"public_read", ctx.auth.public_read()},
                          {"estop", ctx.estop.to_json()},
                          {"disarmed_by_restart", ctx.armed_memory.disarmed_by_restart()},
                          {"fear_classes", ctx.controller ? json(ctx.controller->fear_classes()) : json::array()}});
  });

  r.add(V::get, "/api/config", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    return json_response(req, http::status::ok, {{"config", ctx.config.redacted()},
                                                 {"saved_file", ctx.config.saved_file().string()}});
  });

  r.add(V::put, "/api/config", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    const json patch = json_body(req);
    const json saved = ctx.config.update(patch);
    return json_response(req, http::status::ok,
                         {{"saved", saved}, {"restart_required", true},
                          {"detail", "validated and saved; it takes effect when startle restarts"}});
  });

  // The robot model the server runs with (joint limits, link lengths), for the dashboard's plots.
  r.add(V::get, "/api/robot", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    const json cfg = ctx.config.redacted();
    const fs::path file = cfg.at("kinematics").at("model_file").get<std::string>();
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    const json model = json::parse(ss.str(), nullptr, false);
    if (!in || model.is_discarded() || !model.is_object() || !model.contains("joints"))
      throw HttpError(http::status::internal_server_error, "cannot read the robot model", {{"file", file.string()}});
    return json_response(req, http::status::ok,
                         {{"name", model.value("name", "")}, {"joints", model["joints"]},
                          {"lengths_mm", model.value("lengths_mm", json::object())}, {"file", file.string()}});
  });

  r.add(V::get, "/api/clients", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    return json_response(req, http::status::ok, ctx.hub.stats());
  });

  r.add(V::get, "/ws", [](const Request& req, const RouteMatch&) -> Response {
    Response res = error_response(req, http::status::upgrade_required, "this endpoint speaks WebSocket only",
                                  "send a WebSocket upgrade request");
    res.set(http::field::upgrade, "websocket");
    return res;
  });
}

}  // namespace startle::server
