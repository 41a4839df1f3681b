// Study sessions (participant and condition metadata grouping trials; the active one takes the
// new trials) and their questionnaire answers.
#include "server/api/api_context.hpp"
#include "server/api/request_body.hpp"

namespace startle::server {
using nlohmann::json;

namespace {

json session_json(ApiContext& ctx, const store::SessionInfo& s) {
  json j = store::to_json(s);
  j["active"] = ctx.session.get() == s.id;
  return j;
}

store::SessionInfo session_or_404(ApiContext& ctx, const std::string& id) {
  auto s = ctx.store.session(id);
  if (!s) throw HttpError(http::status::not_found, "no such session", {{"id", id}});
  return *s;
}

void check_metadata(const json& body) {
  if (body.contains("metadata") && !body["metadata"].is_object())
    throw HttpError(http::status::bad_request, "field 'metadata' must be an object");
  for (const char* k : {"participant", "condition", "notes"}) optional_string(body, k);
}

}  // namespace

void add_session_routes(Router& r, ApiContext& ctx) {
  using V = http::verb;
  r.add(V::get, "/api/sessions", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    json list = json::array();
    for (const auto& s : ctx.store.sessions()) list.push_back(session_json(ctx, s));
    return json_response(req, http::status::ok, {{"sessions", list}});
  });

  r.add(V::post, "/api/sessions", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    const json body = json_body(req, true);
    check_metadata(body);
    if (body.contains("activate") && !body["activate"].is_boolean())
      throw HttpError(http::status::bad_request, "field 'activate' must be a boolean");
    const auto s = ctx.store.create_session(optional_string(body, "participant").value_or(""),
                                            optional_string(body, "condition").value_or(""),
                                            optional_string(body, "notes").value_or(""),
                                            body.value("metadata", json::object()));
    if (body.value("activate", true)) ctx.session.set(s.id);
    return json_response(req, http::status::created, session_json(ctx, s));
  });

  r.add(V::get, "/api/sessions/{id}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto s = session_or_404(ctx, m.params.at("id"));
    json j = session_json(ctx, s);
    store::TrialFilter f;
    f.session_id = s.id;
    f.limit = 1000;
    j["trials"] = ctx.store.trials(f)["trials"];
    // Participants' answers are never public, even when the rest of the session is.
    if (ctx.auth.request_ok(req)) j["surveys"] = ctx.store.surveys(s.id);
    else j["surveys_hidden"] = "survey answers need the operator token";
    return json_response(req, http::status::ok, j);
  });

  r.add(V::put, "/api/sessions/{id}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    const json body = json_body(req);
    check_metadata(body);
    if (!ctx.store.update_session(m.params.at("id"), body))
      throw HttpError(http::status::not_found, "no such session", {{"id", m.params.at("id")}});
    return json_response(req, http::status::ok, session_json(ctx, session_or_404(ctx, m.params.at("id"))));
  });

  r.add(V::post, "/api/sessions/{id}/activate", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    const auto s = session_or_404(ctx, m.params.at("id"));
    if (s.ended_at) throw HttpError(http::status::conflict, "the session has ended");
    ctx.session.set(s.id);
    return json_response(req, http::status::ok, session_json(ctx, s));
  });

  r.add(V::post, "/api/sessions/{id}/end", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    if (!ctx.store.end_session(m.params.at("id")))
      throw HttpError(http::status::not_found, "no such session", {{"id", m.params.at("id")}});
    if (ctx.session.get() == m.params.at("id")) ctx.session.set("");
    return json_response(req, http::status::ok, session_json(ctx, session_or_404(ctx, m.params.at("id"))));
  });

  r.add(V::post, "/api/sessions/{id}/surveys", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    const auto s = session_or_404(ctx, m.params.at("id"));
    const json body = json_body(req);
    if (!body.contains("answers") || !body["answers"].is_object())
      throw HttpError(http::status::bad_request, "field 'answers' must be an object");
    const auto trial = optional_string(body, "trial_id").value_or("");
    if (!trial.empty() && !ctx.store.has_trial(trial))
      throw HttpError(http::status::bad_request, "no such trial", {{"trial_id", trial}});
    ctx.store.add_survey(s.id, trial, body["answers"]);
    return json_response(req, http::status::created, {{"surveys", ctx.store.surveys(s.id)}});
  });
}

}  // namespace startle::server
