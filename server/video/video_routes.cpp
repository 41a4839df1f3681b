// POST/GET /api/trials/{id}/video, POST /api/survey-videos, GET /api/survey-videos/{id}[/file].
#include "server/video/video_routes.hpp"

#include <spdlog/spdlog.h>

#include "core/video/video_error.hpp"
#include "core/video/video_jobs.hpp"
#include "server/api/request_body.hpp"
#include "server/http/file_response.hpp"
#include "server/http/http_util.hpp"
#include "server/video/camera_upload.hpp"
#include "server/video/study_video_resolver.hpp"
#include "server/video/video_config.hpp"

namespace startle::server {
using nlohmann::json;

namespace {

// Owns the worker and the bus subscription; unsubscribes before the worker goes away.
struct VideoService {
  VideoService(store::Store& store, VideoSettings s, pipeline::EventBus& bus)
      : settings(std::move(s)), jobs(store, settings.params), bus_(bus) {
    if (settings.capture == "always")
      subscription_ = bus_.subscribe([this](const pipeline::TrialEvent& e) {
        if (e.type != pipeline::event::kTrialDone || e.trial_id.empty()) return;
        try {
          jobs.request_trial(e.trial_id, 10.0);
        } catch (const std::exception& ex) {
          spdlog::warn("video: cannot queue trial {}: {}", e.trial_id, ex.what());
        }
      });
  }
  ~VideoService() {
    if (subscription_) bus_.unsubscribe(subscription_);
  }
  VideoSettings settings;
  video::VideoJobs jobs;

 private:
  pipeline::EventBus& bus_;
  std::shared_ptr<pipeline::EventBus::Subscription> subscription_;
};

void require_enabled(const VideoService& s) {
  if (s.settings.capture == "off") throw HttpError(http::status::conflict, "video capture is off (video.capture)");
}

// The trial must exist (404) and be complete (409).
void check_trial(ApiContext& ctx, const std::string& id) {
  if (!store::is_safe_name(id)) throw HttpError(http::status::not_found, "no such trial", {{"id", id}});
  const auto t = ctx.store.trial(id);
  if (!t) throw HttpError(http::status::not_found, "no such trial", {{"id", id}});
  const std::string status = t->value("status", "");
  if (status != store::kDone)
    throw HttpError(http::status::conflict, "only completed trials have a video", {{"id", id}, {"status", status}});
}

std::vector<std::string> string_list(const json& body, const std::string& key, bool required) {
  if (!body.contains(key)) {
    if (required) throw HttpError(http::status::bad_request, "'" + key + "' is required");
    return {};
  }
  const auto& a = body[key];
  if (!a.is_array()) throw HttpError(http::status::bad_request, "'" + key + "' must be an array of strings");
  std::vector<std::string> out;
  for (const auto& x : a) {
    if (!x.is_string()) throw HttpError(http::status::bad_request, "'" + key + "' must be an array of strings");
    out.push_back(x.get<std::string>());
  }
  return out;
}

// A string field parsed by `parse` (which throws VideoError for an unknown name): 400 naming the known ones.
template <class Parse>
auto named_value(const json& value, const char* what, Parse parse, std::initializer_list<const char*> known) {
  try {
    if (!value.is_string()) throw video::VideoError(std::string(what) + " must be a string");
    return parse(value.get<std::string>());
  } catch (const video::VideoError& e) {
    throw HttpError(http::status::bad_request, e.what(), {{"known", std::vector<std::string>(known.begin(), known.end())}});
  }
}

video::VideoSource source_of(const json& value) {
  return named_value(value, "video source", video::parse_video_source, {"render", "camera"});
}

video::VideoStyle style_of(const json& value) {
  return named_value(value, "video style", video::parse_video_style, {"analysis", "stimulus"});
}

}  // namespace

study::StudyVideoResolver add_video_routes(Router& r, ApiContext& ctx, pipeline::EventBus& bus, const config::Config& cfg) {
  using V = http::verb;
  auto service = std::make_shared<VideoService>(ctx.store, video_settings(cfg), bus);

  r.add(V::post, "/api/trials/{id}/video", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    require_enabled(*service);
    const auto& id = m.params.at("id");
    check_trial(ctx, id);
    // An empty body or {} is the analysis style; {"style": "stimulus"} the rendered robot.
    const json body = req.body().empty() ? json::object() : json_body(req);
    if (!body.is_object()) throw HttpError(http::status::bad_request, "the body must be a JSON object, e.g. {\"style\": \"stimulus\"}");
    for (auto it = body.begin(); it != body.end(); ++it)
      if (it.key() != "style") throw HttpError(http::status::bad_request, "unknown field '" + it.key() + "'", {{"known", {"style"}}});
    const auto style = style_of(body.value("style", json("analysis")));
    try {
      auto s = service->jobs.request_trial(id, 0, style);
      s["trial_id"] = id;
      return json_response(req, http::status::accepted, s);
    } catch (const video::VideoError& e) {
      throw HttpError(http::status::service_unavailable, e.what());
    }
  });

  r.add(V::get, "/api/trials/{id}/video", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto& id = m.params.at("id");
    if (!store::is_safe_name(id) || !ctx.store.has_trial(id))
      throw HttpError(http::status::not_found, "no such trial", {{"id", id}});
    const auto q = parse_query(m.query);
    const auto it = q.find("style");
    auto s = service->jobs.trial_status(id, style_of(json(it == q.end() ? "analysis" : it->second)));
    s["trial_id"] = id;
    return json_response(req, http::status::ok, s);
  });

  r.add(V::post, "/api/survey-videos", [&ctx, service](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    require_enabled(*service);
    const json body = json_body(req);
    for (auto it = body.begin(); it != body.end(); ++it)
      if (it.key() != "trials" && it.key() != "titles" && it.key() != "style" && it.key() != "source")
        throw HttpError(http::status::bad_request, "unknown field '" + it.key() + "'",
                        {{"known", {"trials", "titles", "style", "source"}}});
    const auto style = style_of(body.value("style", json("analysis")));
    const auto source = source_of(body.value("source", json("render")));
    const auto trials = string_list(body, "trials", true);
    const auto titles = string_list(body, "titles", false);
    if (trials.empty() || trials.size() > 50) throw HttpError(http::status::bad_request, "'trials' must list 1 to 50 trial ids");
    if (titles.size() > trials.size()) throw HttpError(http::status::bad_request, "more titles than trials");
    for (const auto& id : trials) check_trial(ctx, id);
    try {
      return json_response(req, http::status::accepted, service->jobs.request_survey(trials, titles, style, source));
    } catch (const video::VideoError& e) {
      throw HttpError(source == video::VideoSource::camera ? http::status::unprocessable_entity : http::status::bad_request, e.what());
    }
  });

  // The dashboard's webcam recording of a trial (see camera_upload.hpp); the cut is queued on the
  // video worker and stored as the trial's camera.webm.
  r.add(V::post, "/api/trials/{id}/camera", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    require_enabled(*service);
    const auto& id = m.params.at("id");
    if (!store::is_safe_name(id) || !ctx.store.has_trial(id))
      throw HttpError(http::status::not_found, "no such trial", {{"id", id}});
    const auto upload = read_camera_upload(req, m.query, ctx.store.data_dir() / "media" / ".video-work");
    try {
      auto s = service->jobs.request_camera(id, upload.file, upload.start_s, upload.duration_s);
      s["trial_id"] = id;
      return json_response(req, http::status::accepted, s);
    } catch (const video::VideoError& e) {
      throw HttpError(http::status::bad_request, e.what());
    }
  });

  r.add(V::get, "/api/trials/{id}/camera", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto& id = m.params.at("id");
    if (!store::is_safe_name(id) || !ctx.store.has_trial(id))
      throw HttpError(http::status::not_found, "no such trial", {{"id", id}});
    auto s = service->jobs.camera_status(id);
    s["trial_id"] = id;
    return json_response(req, http::status::ok, s);
  });

  r.add(V::get, "/api/survey-videos/{id}", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    auto s = service->jobs.survey_status(m.params.at("id"));
    if (!s) throw HttpError(http::status::not_found, "no such survey video", {{"id", m.params.at("id")}});
    return json_response(req, http::status::ok, *s);
  });

  r.add(V::get, "/api/survey-videos/{id}/file", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto& id = m.params.at("id");
    auto s = service->jobs.survey_status(id);
    if (!s) throw HttpError(http::status::not_found, "no such survey video", {{"id", id}});
    if ((*s)["status"] != "done")
      throw HttpError(http::status::conflict, "the survey video is not ready", {{"id", id}, {"status", (*s)["status"]}});
    return file_response(req, service->jobs.survey_file(id), video::video_mime(service->jobs.params().encoder.format),
                         "private, max-age=86400");
  });

  return [service, &store = ctx.store](const startle::study::StudyVideo& v) {
    return resolve_study_video(v, store, service->jobs);
  };
}

}  // namespace startle::server
