// The running server: store, auth, streams, REST routes and the HTTP/WebSocket listener on a
// small thread pool, fed by the EventBus (each trial event is stored, then streamed — so a
// client sees trial_done only after the trial is committed). Used by `startle serve`, the
// stream bench and the in-process tests.
#pragma once
#include <boost/asio.hpp>

#include <filesystem>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/store/store.hpp"
#include "core/store/trial_recorder.hpp"
#include "server/api/api_context.hpp"
#include "server/http/http_server.hpp"

namespace startle::server {

struct ServerAppOptions {
  std::optional<std::string> bind;          // overrides server.bind
  std::optional<unsigned short> port;       // overrides server.port (0: any free port)
  std::ostream* announce = nullptr;         // where a newly generated token is printed once
  std::filesystem::path scenarios_dir;      // built-in scenarios (default <home>/config/scenarios)
  std::filesystem::path openapi_file;       // default <home>/server/openapi.json
  std::string controller_missing;           // without a controller: why (reported by 503s)
};

class ServerApp {
 public:
  ServerApp(const config::Config& cfg, pipeline::EventBus& bus, TrialController* controller,
            const ServerAppOptions& options = {});
  ~ServerApp();
  ServerApp(const ServerApp&) = delete;
  ServerApp& operator=(const ServerApp&) = delete;

  void start();  // binds (throws if it cannot) and starts the I/O threads
  unsigned short port() const { return http_->port(); }
  const std::string& bind_address() const { return http_options_.bind; }
  // Graceful: stop accepting, abort the running trial, store everything published, close the
  // streams, checkpoint the store, stop the threads. Idempotent.
  void stop();

  const std::string& token() const { return auth_->token(); }
  store::Store& store() { return *store_; }
  StreamHub& hub() { return *hub_; }
  const Router& router() const { return router_; }
  ActiveSession& session() { return session_; }
  boost::asio::io_context& io() { return ioc_; }

 private:
  pipeline::EventBus& bus_;
  TrialController* controller_;
  boost::asio::io_context ioc_;
  std::optional<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> work_;
  std::vector<std::thread> threads_;
  int thread_count_ = 2;
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<OperatorAuth> auth_;
  std::unique_ptr<StreamHub> hub_;
  std::unique_ptr<ScenarioLibrary> scenarios_;
  std::unique_ptr<ConfigState> config_;
  std::unique_ptr<EstopLatch> estop_;
  std::unique_ptr<ArmedMemory> armed_memory_;
  ActiveSession session_;
  std::unique_ptr<ApiContext> ctx_;
  std::unique_ptr<store::TrialRecorder> recorder_;
  Router router_;
  HttpServerOptions http_options_;
  std::unique_ptr<HttpServer> http_;
  std::shared_ptr<pipeline::EventBus::Subscription> subscription_;
  bool started_ = false, stopped_ = false;
};

// What user scenarios may name: the controller's classifier classes and detector objects, else
// the configured relation table's classes and detector sidecar's class map.
ScenarioVocabulary scenario_vocabulary(const config::Config& cfg, const TrialController* controller);

// Loads the OpenAPI document (throws with the path when missing or malformed).
nlohmann::json load_openapi(const std::filesystem::path& file);

}  // namespace startle::server
