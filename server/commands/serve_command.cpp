// `startle serve`: load the config (plus updates saved through the API), start the HTTP/WebSocket
// server, run until SIGINT/SIGTERM, then shut down gracefully.
#include <boost/asio/signal_set.hpp>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/util/logging.hpp"
#include <spdlog/spdlog.h>
#include "server/app/fear_trial_controller.hpp"
#include "server/app/server_app.hpp"
#include "server/cli/command_registry.hpp"

namespace {

struct ServeOptions {
  std::string config;
  std::vector<std::string> overrides;
  int port = -1;
  std::string bind;
  bool no_fear = false;
};

// The config file, then the document saved by PUT /api/config in the data dir, then --set.
startle::config::Config load_serve_config(const ServeOptions& o) {
  using namespace startle::config;
  const std::filesystem::path file = o.config.empty() ? default_config_path() : std::filesystem::path(o.config);
  Config first = load_config(file, o.overrides);
  const auto saved = std::filesystem::path(first.at("server.data_dir").get<std::string>()) / "config.json";
  std::ifstream in(saved);
  if (!in) return first;
  std::stringstream ss;
  ss << in.rdbuf();
  auto saved_doc = nlohmann::json::parse(ss.str(), nullptr, false);
  std::ifstream base_in(file);
  std::stringstream base_ss;
  base_ss << base_in.rdbuf();
  auto doc = nlohmann::json::parse(base_ss.str(), nullptr, false);
  if (saved_doc.is_discarded() || !saved_doc.is_object() || doc.is_discarded()) {
    spdlog::warn("ignoring {}: not a JSON object", saved.string());
    return first;
  }
  doc.merge_patch(saved_doc);
  for (const auto& a : o.overrides) apply_override(doc, a);
  Config merged = validate_config(doc, file.string() + " + " + saved.string(), file.parent_path());
  merged.file = file;
  return merged;
}

int serve(const ServeOptions& o) {
  using namespace startle;
  auto cfg = load_serve_config(o);
  setup_logging(cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());

  pipeline::EventBus bus;
  server::ServerAppOptions options;
  // The fear module on the configured robot. Without it (a model or the robot could not be set
  // up) the server still serves the dashboard, trials and studies; control routes answer 503.
  std::unique_ptr<server::FearTrialController> fear;
  if (o.no_fear) {
    options.controller_missing = "started with --no-fear";
  } else {
    try {
      fear = std::make_unique<server::FearTrialController>(cfg, bus);
      spdlog::info("fear module ready on the {} robot", cfg.at("robot.kind").get<std::string>());
    } catch (const std::exception& e) {
      spdlog::error("the fear module could not be started: {}", e.what());
      options.controller_missing = std::string("the fear module could not be started: ") + e.what();
    }
  }
  server::TrialController* controller = fear.get();

  if (!o.bind.empty()) options.bind = o.bind;
  if (o.port >= 0) options.port = static_cast<unsigned short>(o.port);
  options.announce = &std::cout;
  server::ServerApp app(cfg, bus, controller, options);

  boost::asio::io_context signal_io;
  boost::asio::signal_set signals(signal_io, SIGINT, SIGTERM);
  int received = 0;
  signals.async_wait([&](const boost::system::error_code& ec, int sig) {
    if (!ec) received = sig;
  });
  app.start();
  spdlog::info("startle {} listening on http://{}:{}", STARTLE_VERSION, app.bind_address(), app.port());
  // One machine-readable line so scripts and tests can find a port chosen with --port 0.
  std::cout << "listening on http://" << app.bind_address() << ":" << app.port() << std::endl;
  signal_io.run();
  spdlog::info("signal {}: shutting down", received);
  app.stop();
  spdlog::info("shutdown complete");
  return 0;
}

startle::cli::CommandRegistration registration{{"", "serve", "Run the server (default command)", [](CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  app.add_option("--config", o->config, "config file (default: config/default.json)")->check(CLI::ExistingFile);
  app.add_option("--port", o->port, "TCP port, 0 for any free port (overrides server.port)")->check(CLI::Range(0, 65535));
  app.add_option("--bind", o->bind, "address to bind (overrides server.bind)");
  app.add_option("--set", o->overrides, "override a config value: KEY.PATH=VALUE (repeatable)");
  app.add_flag("--no-fear", o->no_fear, "serve without the fear module (no robot, no models; control routes answer 503)");
  return [o] { return serve(*o); };
}}};

}  // namespace
