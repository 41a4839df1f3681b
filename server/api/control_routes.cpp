// Operator control: arm/disarm, stop, e-stop (latching) and its reset, fear class mode,
// sensitivity — over REST and as /ws "control" messages (the same perform_control()).
#include "server/api/api_context.hpp"
#include "server/api/request_body.hpp"

namespace startle::server {
using nlohmann::json;

TrialController& controller_of(ApiContext& ctx) {
  if (!ctx.controller)
    throw HttpError(http::status::service_unavailable, "no trial controller in this server",
                    ctx.controller_missing.empty() ? "the fear module is not running" : ctx.controller_missing);
  return *ctx.controller;
}

namespace {

FearClassMode parse_fear_class_mode(const json& body, const std::vector<std::string>& classes) {
  FearClassMode m;
  m.mode = required_string(body, "mode");
  auto known = [&](const std::string& c) { return std::find(classes.begin(), classes.end(), c) != classes.end(); };
  if (m.mode == "fixed") {
    m.fixed_class = required_string(body, "class");
    if (!known(m.fixed_class)) throw HttpError(http::status::bad_request, "unknown fear class", {{"known", classes}});
  } else if (m.mode == "per_sound") {
    if (!body.contains("per_sound") || !body["per_sound"].is_object())
      throw HttpError(http::status::bad_request, "'per_sound' must be an object: sound class → fear class");
    for (auto it = body["per_sound"].begin(); it != body["per_sound"].end(); ++it) {
      if (!it.value().is_string() || !known(it.value().get<std::string>()))
        throw HttpError(http::status::bad_request, "unknown fear class for sound '" + it.key() + "'", {{"known", classes}});
      m.per_sound[it.key()] = it.value().get<std::string>();
    }
  } else if (m.mode != "random") {
    throw HttpError(http::status::bad_request, "'mode' must be random, fixed or per_sound");
  }
  return m;
}

}  // namespace

json perform_control(ApiContext& ctx, const json& msg) {
  const std::string action = required_string(msg, "action");
  const std::string source = msg.contains("type") ? "ws" : "rest";  // /ws control messages carry a type
  if (action == "estop") {
    // Latched before anything else, and even without a controller: from here on nothing starts.
    ctx.estop.engage(optional_string(msg, "reason").value_or("emergency stop"), source);
    ctx.armed_memory.set(false);
    json state = nullptr;
    if (ctx.controller) {
      auto& c = *ctx.controller;
      state = call_controller([&] {
        c.estop();
        return c.state();
      });
    }
    return {{"state", state}, {"estop", ctx.estop.to_json()}};
  }
  if (action == "reset") {
    const bool was = ctx.estop.reset(source);
    return {{"state", ctx.controller ? ctx.controller->state() : json(nullptr)}, {"estop", ctx.estop.to_json()},
            {"was_latched", was}};
  }
  auto& c = controller_of(ctx);
  return call_controller([&]() -> json {
    if (action == "arm") {
      start_unless_latched(ctx, "arm", [&] {  // an E-STOP during arm() disarms again
        c.arm();
        return 0;
      });
      ctx.armed_memory.set(true);
    } else if (action == "disarm") {
      c.disarm();
      ctx.armed_memory.set(false);
    }
    else if (action == "stop") c.stop(optional_string(msg, "reason").value_or("operator stop"));
    else if (action == "fear_class") c.set_fear_class_mode(parse_fear_class_mode(msg, c.fear_classes()));
    else if (action == "sensitivity") {
      const auto v = optional_number(msg, "value", 0, 1);
      if (!v) throw HttpError(http::status::bad_request, "missing field 'value' (0..1)");
      c.set_sensitivity(*v);
    } else if (action == "run") {
      const auto name = required_string(msg, "scenario");
      const auto file = ctx.scenarios.file_of(name);
      if (!file) throw HttpError(http::status::not_found, "no such scenario", {{"name", name}});
      RunOptions o;
      if (auto seed = optional_integer(msg, "seed", 0, INT64_MAX)) o.seed = static_cast<std::uint64_t>(*seed);
      const auto id = start_unless_latched(ctx, "run", [&] { return c.run_scenario(*file, o); });
      return {{"trial_id", id}, {"state", c.state()}};
    } else {
      throw HttpError(http::status::bad_request, "unknown control action",
                      {{"action", action}, {"known", {"arm", "disarm", "stop", "estop", "reset", "fear_class", "sensitivity", "run"}}});
    }
    return {{"state", c.state()}, {"estop", ctx.estop.to_json()}};
  });
}

void add_control_routes(Router& r, ApiContext& ctx) {
  using V = http::verb;
  for (const std::string action : {"arm", "disarm", "stop", "estop", "reset"}) {
    r.add(V::post, "/api/control/" + action, [&ctx, action](const Request& req, const RouteMatch&) {
      ctx.auth.require(req);
      json body = json_body(req, true);
      body["action"] = action;
      return json_response(req, http::status::ok, perform_control(ctx, body));
    });
  }
  r.add(V::put, "/api/control/fear_class", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    json body = json_body(req);
    body["action"] = "fear_class";
    return json_response(req, http::status::ok, perform_control(ctx, body));
  });
  r.add(V::put, "/api/control/sensitivity", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    json body = json_body(req);
    body["action"] = "sensitivity";
    return json_response(req, http::status::ok, perform_control(ctx, body));
  });
}

}  // namespace startle::server
