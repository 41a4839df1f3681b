// Stored trials: the filtered list, one trial with its events, scores and timings, and its media
// files (clip, views, speech, video) with ETag and byte ranges.
#include "server/api/api_context.hpp"
#include "server/http/file_response.hpp"
#include "server/http/http_util.hpp"

namespace startle::server {
using nlohmann::json;

namespace {

int int_param(const std::map<std::string, std::string>& q, const std::string& key, int def, int min, int max) {
  auto it = q.find(key);
  if (it == q.end()) return def;
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != it->second.size())
    throw HttpError(http::status::bad_request, "query parameter '" + key + "' must be an integer");
  if (v < min || v > max)
    throw HttpError(http::status::bad_request, "query parameter '" + key + "' out of range", {{"min", min}, {"max", max}});
  return static_cast<int>(v);
}

}  // namespace

void add_trial_routes(Router& r, ApiContext& ctx) {
  using V = http::verb;
  r.add(V::get, "/api/trials", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto q = parse_query(m.query);
    static const std::vector<std::string> known = {"session", "scenario", "verdict", "status", "limit", "offset"};
    for (const auto& [k, v] : q)
      if (std::find(known.begin(), known.end(), k) == known.end())
        throw HttpError(http::status::bad_request, "unknown query parameter '" + k + "'", {{"known", known}});
    store::TrialFilter f;
    auto opt = [&](const char* k) -> std::optional<std::string> {
      auto it = q.find(k);
      return it == q.end() ? std::nullopt : std::optional<std::string>(it->second);
    };
    f.session_id = opt("session");
    f.scenario = opt("scenario");
    f.verdict = opt("verdict");
    f.status = opt("status");
    f.limit = int_param(q, "limit", 100, 1, 1000);
    f.offset = int_param(q, "offset", 0, 0, 1 << 30);
    return json_response(req, http::status::ok, ctx.store.trials(f));
  });

  r.add(V::get, "/api/trials/{id}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    auto t = ctx.store.trial(m.params.at("id"));
    if (!t) throw HttpError(http::status::not_found, "no such trial", {{"id", m.params.at("id")}});
    return json_response(req, http::status::ok, *t);
  });

  r.add(V::get, "/api/trials/{id}/media", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto& id = m.params.at("id");
    if (!store::is_safe_name(id) || !ctx.store.has_trial(id))
      throw HttpError(http::status::not_found, "no such trial", {{"id", id}});
    json list = json::array();
    for (const auto& x : ctx.store.media_list(id)) list.push_back(store::to_json(x));
    return json_response(req, http::status::ok, {{"media", list}});
  });

  r.add(V::get, "/api/trials/{id}/media/{name}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto& id = m.params.at("id");
    const auto& name = m.params.at("name");
    if (!store::is_safe_name(id) || !store::is_safe_name(name))
      throw HttpError(http::status::bad_request, "bad trial id or media name");
    auto media = ctx.store.media(id, name);
    if (!media) throw HttpError(http::status::not_found, "no such media", {{"trial", id}, {"name", name}});
    // Stored media never change: cache them for a long time, revalidate with the ETag.
    return file_response(req, media->path, media->mime, "private, max-age=86400");
  });
}

}  // namespace startle::server
