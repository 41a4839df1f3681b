#include "server/app/server_app.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>

#include "core/fusion/relation_table.hpp"
#include "core/util/json_limits.hpp"
#include "models/detector/detector_spec.hpp"
#include "server/events/event_json.hpp"
#include "server/http/static_files.hpp"
#include "server/motion/motion_routes.hpp"
#include "server/study/study_routes.hpp"
#include "server/video/video_routes.hpp"

namespace startle::server {
namespace fs = std::filesystem;
using nlohmann::json;

json load_openapi(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read the OpenAPI document " + file.string());
  std::stringstream ss;
  ss << in.rdbuf();
  json j = json::parse(ss.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("paths"))
    throw std::runtime_error("the OpenAPI document " + file.string() + " is not valid");
  return j;
}

ScenarioVocabulary scenario_vocabulary(const config::Config& cfg, const TrialController* controller) {
  ScenarioVocabulary v;
  if (controller) {
    v.sound_classes = controller->sound_classes();
    v.objects = controller->detector_objects();
  }
  // Without the fear module: the classes of the relation table (the paper's, which the shipped
  // classifier has) and what the configured detector's class map reports.
  if (v.sound_classes.empty() || v.objects.empty()) {
    try {
      const auto table = fusion::RelationTable::load(cfg.at("fusion.relations").get<std::string>());
      if (v.sound_classes.empty()) v.sound_classes = table.sound_classes();
      if (v.objects.empty()) {
        try {
          v.objects = detector::reportable_objects(detector::load_detector_spec(cfg.at("detector.model").get<std::string>()));
        } catch (const std::exception& e) {
          spdlog::warn("scenario objects: cannot read the detector's class map ({}); using the relation table's objects", e.what());
          v.objects = table.objects();
        }
      }
    } catch (const std::exception& e) {
      spdlog::warn("scenario vocabulary: {}; user scenarios are checked against the schema only", e.what());
    }
  }
  return v;
}

ServerApp::ServerApp(const config::Config& cfg, pipeline::EventBus& bus, TrialController* controller,
                     const ServerAppOptions& options)
    : bus_(bus), controller_(controller) {
  const json& s = cfg.root.at("server");
  const fs::path data_dir = s.at("data_dir").get<std::string>();
  thread_count_ = s.at("threads").get<int>();
  store_ = std::make_unique<store::Store>(data_dir, cfg.root.at("store").at("synchronous").get<std::string>() == "full");
  auth_ = std::make_unique<OperatorAuth>(s.at("operator_token").get<std::string>(), data_dir,
                                         s.at("public_read").get<bool>(), options.announce);

  StreamHubOptions hub_options;
  const json& ws = s.at("ws");
  hub_options.ws.max_queued_droppable = ws.at("max_queued_frames").get<std::size_t>();
  hub_options.ws.max_queued_events = ws.at("max_queued_events").get<std::size_t>();
  hub_options.ws.max_queued_event_bytes = ws.at("max_queued_event_bytes").get<std::size_t>();
  hub_options.ws.event_write_timeout = std::chrono::milliseconds(ws.at("event_write_timeout_ms").get<int>());
  hub_options.ws.ping_interval = std::chrono::milliseconds(ws.at("ping_interval_ms").get<int>());
  hub_options.ws.max_incoming_bytes = ws.at("max_incoming_bytes").get<std::size_t>();
  hub_options.allowed_origins = s.at("allowed_origins").get<std::vector<std::string>>();
  hub_options.public_read = s.at("public_read").get<bool>();
  hub_ = std::make_unique<StreamHub>(
      hub_options, [this](const std::string& t) { return auth_->token_ok(t); },
      [this](const json& msg) { return perform_control(*ctx_, msg); });

  const fs::path home = config::startle_home();
  scenarios_ = std::make_unique<ScenarioLibrary>(
      options.scenarios_dir.empty() ? home / "config" / "scenarios" : options.scenarios_dir, data_dir / "scenarios",
      scenario_vocabulary(cfg, controller_));
  config_ = std::make_unique<ConfigState>(cfg, data_dir / "config.json");
  estop_ = std::make_unique<EstopLatch>(data_dir / "estop.json");
  armed_memory_ = std::make_unique<ArmedMemory>(data_dir / "armed");
  // Every client hears at once that the latch changed (a "state" message with the controller's
  // state beside it); the dashboard's banner follows it.
  estop_->set_on_change([this](const json& latch) {
    json data = controller_ ? controller_->state() : json::object();
    data["estop"] = latch;
    hub_->publish_state(std::move(data));
  });
  if (estop_->latched() && controller_) controller_->disarm();  // latched before the restart: stays safe
  ctx_ = std::unique_ptr<ApiContext>(new ApiContext{
      *store_, *auth_, *hub_, *scenarios_, controller_, *config_, session_, *estop_, *armed_memory_,
      load_openapi(options.openapi_file.empty() ? home / "server" / "openapi.json" : options.openapi_file),
      options.controller_missing});
  recorder_ = std::make_unique<store::TrialRecorder>(*store_, [this] { return session_.get(); });

  add_api_routes(router_, *ctx_);
  auto study_options = study::study_routes_options(cfg);
  study_options.resolve_video = add_video_routes(router_, *ctx_, bus_, cfg);
  add_motion_routes(router_, *ctx_, cfg);
  study::add_study_routes(router_, study_options, [this](const Request& req) { return auth_->request_ok(req); });
  auto static_files = std::make_shared<StaticFiles>(s.at("web_root").get<std::string>());
  router_.set_fallback([static_files](const Request& req, const RouteMatch&) { return static_files->serve(req); });

  http_options_.bind = options.bind.value_or(s.at("bind").get<std::string>());
  http_options_.port = options.port.value_or(static_cast<unsigned short>(s.at("port").get<int>()));
  http_options_.max_body_bytes = s.at("max_body_bytes").get<std::size_t>();
  http_options_.max_header_bytes = s.at("max_header_bytes").get<std::size_t>();
  http_options_.request_timeout = std::chrono::seconds(s.at("request_timeout_s").get<int>());
  http_options_.upgrade = hub_.get();
  http_options_.allowed_hosts = HostAllowlist(http_options_.bind, s.at("allowed_hosts").get<std::vector<std::string>>());
  http_ = std::make_unique<HttpServer>(ioc_, http_options_, router_);
}

ServerApp::~ServerApp() {
  try {
    stop();
  } catch (const std::exception& e) {
    spdlog::error("server shutdown: {}", e.what());
  }
}

void ServerApp::start() {
  if (started_) return;
  try {
    http_->start();
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("cannot listen on " + http_options_.bind + ":" + std::to_string(http_options_.port) +
                             ": " + e.code().message());
  }
  config_->set_listening(http_options_.bind, http_->port());
  // Store first, then stream: whoever sees trial_done can read the committed trial.
  subscription_ = bus_.subscribe(
      [this](const pipeline::TrialEvent& e) {
        json data = event_data(e);  // once, for the store and the stream
        if (!e.trial_id.empty()) recorder_->record(e, data);
        hub_->publish(e, std::move(data));
      },
      8);
  if (controller_) controller_->start_live_feed([this] { return hub_->has_subscribers(kTopicFrames); });
  work_.emplace(boost::asio::make_work_guard(ioc_));
  for (int i = 0; i < thread_count_; ++i)
    threads_.emplace_back([this] {
      // Handlers guard themselves; should anything still escape (from inside Beast or Asio),
      // the thread logs it and goes back to serving instead of taking the process down.
      for (;;) {
        try {
          ioc_.run();
          return;
        } catch (const std::exception& e) {
          spdlog::error("I/O thread: uncaught exception: {}", util::printable(e.what()));
        } catch (...) {
          spdlog::error("I/O thread: uncaught non-standard exception");
        }
      }
    });
  started_ = true;
}

void ServerApp::stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  http_->stop();
  if (controller_) {
    try {
      controller_->shutdown();
    } catch (const std::exception& e) {
      spdlog::error("aborting the running trial failed: {}", e.what());
    }
  }
  bus_.flush();  // everything published so far is stored and handed to the streams
  bus_.unsubscribe(subscription_);
  hub_->close_all("server shutting down");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (hub_->client_count() > 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  try {
    store_->checkpoint();
  } catch (const std::exception& e) {
    spdlog::warn("store checkpoint at shutdown failed: {}", e.what());
  }
  work_.reset();
  ioc_.stop();
  for (auto& t : threads_) t.join();
  threads_.clear();
}

}  // namespace startle::server
