// The scenario library (list, get, create/update from JSON or multipart with uploaded sound and
// photos, delete), running a scenario, and triggering a trial from an uploaded sound.
#include "server/api/api_context.hpp"
#include "server/api/request_body.hpp"
#include "server/http/file_response.hpp"
#include "server/http/http_util.hpp"
#include "server/http/static_files.hpp"

namespace startle::server {
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxSoundBytes = 32 * 1024 * 1024;

std::string param(const RouteMatch& m, const std::string& k) { return m.params.at(k); }

std::optional<std::uint64_t> parse_seed(const std::string& text) {
  if (text.empty()) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c)) || v > (UINT64_MAX - 9) / 10)
      throw HttpError(http::status::bad_request, "'seed' must be a non-negative integer");
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return v;
}

}  // namespace

void add_scenario_routes(Router& r, ApiContext& ctx) {
  using V = http::verb;
  r.add(V::get, "/api/scenarios", [&ctx](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    return json_response(req, http::status::ok,
                         {{"scenarios", ctx.scenarios.list()}, {"vocabulary", ctx.scenarios.vocabulary().to_json()}});
  });

  r.add(V::get, "/api/scenarios/{name}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    auto s = ctx.scenarios.get(param(m, "name"));
    if (!s) throw HttpError(http::status::not_found, "no such scenario", {{"name", param(m, "name")}});
    return json_response(req, http::status::ok, *s);
  });

  r.add(V::put, "/api/scenarios/{name}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    json scenario;
    std::vector<FormPart> files;
    if (is_multipart(req)) {
      auto parts = multipart_body(req);
      const FormPart* s = find_part(parts, "scenario");
      if (!s) throw HttpError(http::status::bad_request, "multipart upload needs a 'scenario' part (JSON)");
      scenario = json_text(s->data, "the 'scenario' part");
      for (auto& p : parts)
        if (p.name != "scenario") {
          if (p.filename.empty()) throw HttpError(http::status::bad_request, "file part without a filename", {{"part", p.name}});
          files.push_back(std::move(p));
        }
    } else {
      scenario = json_body(req);
    }
    const bool created = ctx.scenarios.put(param(m, "name"), scenario, files);
    return json_response(req, created ? http::status::created : http::status::ok, *ctx.scenarios.get(param(m, "name")));
  });

  r.add(V::delete_, "/api/scenarios/{name}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    if (!ctx.scenarios.remove(param(m, "name")))
      throw HttpError(http::status::not_found, "no such user scenario", {{"name", param(m, "name")}});
    return json_response(req, http::status::ok, {{"deleted", param(m, "name")}});
  });

  r.add(V::get, "/api/scenarios/{name}/files/{file}", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    auto f = ctx.scenarios.user_file(param(m, "name"), param(m, "file"));
    if (!f) throw HttpError(http::status::not_found, "no such scenario file");
    return file_response(req, *f, mime_type_for(*f));
  });

  r.add(V::post, "/api/scenarios/{name}/run", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    ctx.estop.require_released("run");
    const json body = json_body(req, true);
    RunOptions o;
    if (auto seed = optional_integer(body, "seed", 0, INT64_MAX)) o.seed = static_cast<std::uint64_t>(*seed);
    const auto file = ctx.scenarios.file_of(param(m, "name"));
    if (!file) throw HttpError(http::status::not_found, "no such scenario", {{"name", param(m, "name")}});
    auto& c = controller_of(ctx);
    const auto id = call_controller([&] { return start_unless_latched(ctx, "run", [&] { return c.run_scenario(*file, o); }); });
    return json_response(req, http::status::accepted, {{"trial_id", id}, {"scenario", param(m, "name")}});
  });

  r.add(V::post, "/api/trigger", [&ctx](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    ctx.estop.require_released("trigger");  // before reading the upload
    TriggerRequest t;
    std::string scene;
    if (is_multipart(req)) {
      const auto parts = multipart_body(req);
      const FormPart* sound = find_part(parts, "sound");
      const FormPart* az = find_part(parts, "azimuth_deg");
      if (!sound || sound->data.empty()) throw HttpError(http::status::bad_request, "missing 'sound' file part");
      if (!az) throw HttpError(http::status::bad_request, "missing 'azimuth_deg' field");
      t.sound_bytes = sound->data;
      t.sound_name = sound->filename;
      t.azimuth_deg = parse_double_field("azimuth_deg", az->data, -180, 180);
      if (const auto* el = find_part(parts, "elevation_deg")) t.elevation_deg = parse_double_field("elevation_deg", el->data, -90, 90);
      if (const auto* s = find_part(parts, "scenario")) scene = s->data;
      if (const auto* s = find_part(parts, "seed")) t.options.seed = parse_seed(s->data);
    } else {
      // A raw audio body with the parameters in the query string.
      const std::string ct(req[http::field::content_type]);
      if (ct.rfind("audio/", 0) != 0 && ct.rfind("application/octet-stream", 0) != 0)
        throw HttpError(http::status::unsupported_media_type, "send multipart/form-data or an audio/* body",
                        {{"content_type", ct}});
      const auto q = parse_query(m.query);
      if (!q.count("azimuth_deg")) throw HttpError(http::status::bad_request, "missing 'azimuth_deg' query parameter");
      if (req.body().empty()) throw HttpError(http::status::bad_request, "empty sound body");
      t.sound_bytes = req.body();
      t.sound_name = "upload";
      t.azimuth_deg = parse_double_field("azimuth_deg", q.at("azimuth_deg"), -180, 180);
      if (q.count("elevation_deg")) t.elevation_deg = parse_double_field("elevation_deg", q.at("elevation_deg"), -90, 90);
      if (q.count("scenario")) scene = q.at("scenario");
      if (q.count("seed")) t.options.seed = parse_seed(q.at("seed"));
    }
    if (t.sound_bytes.size() > kMaxSoundBytes)
      throw HttpError(http::status::payload_too_large, "sound too large", {{"limit_bytes", kMaxSoundBytes}});
    if (!scene.empty()) {
      auto f = ctx.scenarios.file_of(scene);
      if (!f) throw HttpError(http::status::not_found, "no such scenario for the scene", {{"name", scene}});
      t.scene_scenario = *f;
    }
    auto& c = controller_of(ctx);
    const auto id = call_controller([&] { return start_unless_latched(ctx, "trigger", [&] { return c.trigger(t); }); });
    return json_response(req, http::status::accepted, {{"trial_id", id}});
  }, RunOn::worker);  // decoding the upload must not hold up the I/O threads
}

}  // namespace startle::server
