// POST/GET /api/motion/demonstrations, GET/DELETE /api/motion/demonstrations/{id},
// POST/GET /api/motion/retrain, GET /api/motion/retrain/{id}.
#include "server/motion/motion_routes.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/store/store.hpp"
#include "server/api/request_body.hpp"
#include "server/http/http_util.hpp"
#include "server/motion/demonstration_store.hpp"
#include "server/motion/demonstration_upload.hpp"
#include "server/motion/retrain_jobs.hpp"

namespace startle::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct MotionService {
  explicit MotionService(const config::Config& cfg)
      : limits(upload_limits(cfg)),
        max_upload_bytes(cfg.root.at("recorder").at("max_upload_bytes").get<std::size_t>()),
        demos(fs::path(cfg.root.at("server").at("data_dir").get<std::string>()) / "motion" / "demonstrations"),
        jobs(retrain_env(cfg), demos) {}
  UploadLimits limits;
  std::size_t max_upload_bytes;
  DemonstrationStore demos;
  RetrainJobs jobs;
};

RetrainParams retrain_params(const json& body, const RetrainParams& defaults) {
  static const std::vector<std::string> known = {"fear_class", "synthetic_demos", "epochs", "patience",
                                                 "max_seconds", "hidden", "mixtures", "seed", "eval_samples"};
  for (auto it = body.begin(); it != body.end(); ++it)
    if (std::find(known.begin(), known.end(), it.key()) == known.end())
      throw HttpError(http::status::bad_request, "unknown field '" + it.key() + "'", {{"known", known}});
  RetrainParams p = defaults;
  p.fear_class = required_string(body, "fear_class");
  auto integer = [&](const char* key, int& out, int lo, int hi) {
    if (auto v = optional_integer(body, key, lo, hi)) out = static_cast<int>(*v);
  };
  integer("synthetic_demos", p.synthetic_demos, 0, 1000);
  integer("epochs", p.epochs, 1, 10000);
  integer("patience", p.patience, 1, 1000);
  integer("hidden", p.hidden, 1, 1024);
  integer("mixtures", p.mixtures, 1, 64);
  integer("eval_samples", p.eval_samples, 2, 1000);
  if (auto v = optional_integer(body, "seed", 0, std::int64_t(1) << 53)) p.seed = static_cast<std::uint64_t>(*v);
  if (auto v = optional_number(body, "max_seconds", 0, 86400)) p.max_seconds = *v;
  return p;
}

}  // namespace

void add_motion_routes(Router& r, ApiContext& ctx, const config::Config& cfg) {
  using V = http::verb;
  auto service = std::make_shared<MotionService>(cfg);

  r.add(V::post, "/api/motion/demonstrations", [&ctx, service](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    if (req.body().size() > service->max_upload_bytes)
      throw HttpError(http::status::payload_too_large, "the demonstration is too large",
                      {{"max_upload_bytes", service->max_upload_bytes}});
    auto clip = parse_demonstration(json_body(req), service->limits);
    const auto m = measure_body(clip);
    const std::string id = service->demos.add(clip);
    clip.id = id;
    spdlog::info("motion: stored demonstration {} ({} frames at {} fps)", id, clip.frames.size(), clip.fps);
    json out = DemonstrationStore::summary(clip);
    out["body"] = {{"shoulder_width_m", m.shoulder_width}, {"l_upper_arm_m", m.l_upper}, {"l_forearm_m", m.l_fore},
                   {"r_upper_arm_m", m.r_upper}, {"r_forearm_m", m.r_fore}};
    return json_response(req, http::status::created, out);
  });

  r.add(V::get, "/api/motion/demonstrations", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto query = parse_query(m.query);
    const auto cls = query.find("fear_class");
    const json list = service->demos.list(cls == query.end() ? std::string() : cls->second);
    return json_response(req, http::status::ok, {{"demonstrations", list}, {"count", list.size()}});
  });

  r.add(V::get, "/api/motion/demonstrations/{id}", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto& id = m.params.at("id");
    const auto clip = service->demos.get(id);
    if (!clip) throw HttpError(http::status::not_found, "no such demonstration", {{"id", id}});
    json out = DemonstrationStore::summary(*clip);
    out["landmarks"] = {11, 13, 15, 12, 14, 16};
    json frames = json::array();
    for (const auto& f : clip->frames) {
      json row = json::array();
      for (const auto* p : {&f.l_shoulder, &f.l_elbow, &f.l_wrist, &f.r_shoulder, &f.r_elbow, &f.r_wrist})
        for (int k = 0; k < 3; ++k) row.push_back((*p)(k));
      frames.push_back(std::move(row));
    }
    out["frames"] = std::move(frames);
    return json_response(req, http::status::ok, out);
  });

  r.add(V::delete_, "/api/motion/demonstrations/{id}", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require(req);
    const auto& id = m.params.at("id");
    if (!service->demos.remove(id)) throw HttpError(http::status::not_found, "no such demonstration", {{"id", id}});
    return json_response(req, http::status::ok, {{"deleted", id}});
  });

  r.add(V::post, "/api/motion/retrain", [&ctx, service](const Request& req, const RouteMatch&) {
    ctx.auth.require(req);
    const auto params = retrain_params(json_body(req), service->jobs.env().defaults);
    return json_response(req, http::status::accepted, service->jobs.start(params));
  });

  r.add(V::get, "/api/motion/retrain", [&ctx, service](const Request& req, const RouteMatch&) {
    ctx.auth.require_read(req);
    return json_response(req, http::status::ok, {{"jobs", service->jobs.list()}});
  });

  r.add(V::get, "/api/motion/retrain/{id}", [&ctx, service](const Request& req, const RouteMatch& m) {
    ctx.auth.require_read(req);
    const auto job = service->jobs.status(m.params.at("id"));
    if (!job) throw HttpError(http::status::not_found, "no such retraining job", {{"id", m.params.at("id")}});
    return json_response(req, http::status::ok, *job);
  });
}

}  // namespace startle::server
