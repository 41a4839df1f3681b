// `startle serve`: load the config, start the HTTP/WebSocket server, run until SIGINT/SIGTERM.
#include <boost/asio.hpp>
#include <iostream>
#include <memory>
#include <thread>

#include "core/config/config_loader.hpp"
#include "core/util/logging.hpp"
#include "server/cli/command_registry.hpp"
#include "server/http/http_server.hpp"
#include "server/http/static_files.hpp"
#include "server/study/study_routes.hpp"

namespace {

struct ServeOptions {
  std::string config;
  std::vector<std::string> overrides;
  int port = 0;
  std::string bind;
};

int serve(const ServeOptions& o) {
  using namespace startle;
  auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  setup_logging(cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());

  server::HttpServerOptions http_options;
  http_options.bind = o.bind.empty() ? cfg.at("server.bind").get<std::string>() : o.bind;
  http_options.port = static_cast<unsigned short>(o.port ? o.port : cfg.at("server.port").get<int>());
  http_options.max_body_bytes = cfg.at("server.max_body_bytes").get<std::size_t>();

  server::Router router;
  router.add(server::http::verb::get, "/api/health", [](const server::Request& req, const server::RouteMatch&) {
    return server::json_response(req, server::http::status::ok, {{"status", "ok"}, {"version", STARTLE_VERSION}});
  });
  server::study::add_study_routes(router, server::study::study_routes_options(cfg), server::study::bearer_token_check(cfg));
  auto static_files = std::make_shared<server::StaticFiles>(cfg.at("server.web_root").get<std::string>());
  router.set_fallback([static_files](const server::Request& req, const server::RouteMatch&) {
    return static_files->serve(req);
  });

  boost::asio::io_context ioc;
  server::HttpServer http(ioc, http_options, router);
  try {
    http.start();
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("cannot listen on " + http_options.bind + ":" + std::to_string(http_options.port) +
                             ": " + e.code().message());
  }
  spdlog::info("startle {} listening on http://{}:{}", STARTLE_VERSION, http_options.bind, http.port());

  boost::asio::signal_set signals(ioc, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int sig) {
    spdlog::info("signal {}: shutting down", sig);
    http.stop();
    ioc.stop();
  });

  const int threads = cfg.at("server.threads").get<int>();
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back([&ioc] { ioc.run(); });
  ioc.run();
  for (auto& t : pool) t.join();
  return 0;
}

startle::cli::CommandRegistration registration{{"", "serve", "Run the server (default command)", [](CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  app.add_option("--config", o->config, "config file (default: config/default.json)")->check(CLI::ExistingFile);
  app.add_option("--port", o->port, "TCP port (overrides server.port)")->check(CLI::Range(1, 65535));
  app.add_option("--bind", o->bind, "address to bind (overrides server.bind)");
  app.add_option("--set", o->overrides, "override a config value: KEY.PATH=VALUE (repeatable)");
  return [o] { return serve(*o); };
}}};

}  // namespace
