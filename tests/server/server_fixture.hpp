// An in-process ServerApp on a free loopback port with a scratch data dir, test scenarios and
// the TestController, for tests that need to drive the pipeline side.
#pragma once
#include <fstream>
#include <memory>

#include "core/config/config_loader.hpp"
#include "server/app/server_app.hpp"
#include "tests/server/test_controller.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/test_env.hpp"

namespace startle::test {

inline config::Config test_config(const std::filesystem::path& dir, const nlohmann::json& server_overrides = {}) {
  nlohmann::json doc = {{"server", {{"port", 0}, {"data_dir", (dir / "data").string()},
                                    {"web_root", (dir / "web").string()}, {"threads", 2},
                                    {"ws", {{"ping_interval_ms", 100}}}}}};
  if (server_overrides.is_object()) doc["server"].merge_patch(server_overrides);
  std::filesystem::create_directories(dir / "web");
  std::ofstream(dir / "web" / "index.html") << "<!doctype html><title>startle</title>";
  return config::validate_config(doc, "test", dir);
}

struct ServerFixture {
  explicit ServerFixture(const std::string& name, const nlohmann::json& server_overrides = {},
                         bool with_controller = true, std::chrono::milliseconds step = std::chrono::milliseconds(5))
      : dir(scratch_dir(name)) {
    std::filesystem::create_directories(dir / "scenarios");
    std::ofstream(dir / "scenarios" / "dog_left.json") << R"({"description": "a dog barks on the left",
      "sound": "/usr/share/sounds/dog.wav", "azimuth_deg": 60, "expected_verdict": "dog"})";
    std::ofstream(dir / "scenarios" / "window_right.json") << R"({"azimuth_deg": -45, "expected_verdict": "window"})";
    if (with_controller) controller = std::make_unique<TestController>(bus, step);
    server::ServerAppOptions o;
    o.scenarios_dir = dir / "scenarios";
    app = std::make_unique<server::ServerApp>(test_config(dir, server_overrides), bus, controller.get(), o);
    app->start();
    http = std::make_unique<HttpClient>("127.0.0.1", app->port());
  }
  ~ServerFixture() {
    app->stop();
    app.reset();
    controller.reset();
  }
  std::unique_ptr<WsClient> ws(const std::map<std::string, std::string>& headers = {}, const std::string& target = "/ws") {
    return std::make_unique<WsClient>("127.0.0.1", app->port(), target, headers);
  }
  // A client whose tiny TCP window makes the server's writes block as soon as it stops reading.
  std::unique_ptr<WsClient> ws_with_small_window() {
    return std::make_unique<WsClient>("127.0.0.1", app->port(), "/ws", std::map<std::string, std::string>{},
                                      std::chrono::seconds(30), 4096);
  }
  std::string token() const { return app->token(); }

  std::filesystem::path dir;
  pipeline::EventBus bus;
  std::unique_ptr<TestController> controller;
  std::unique_ptr<server::ServerApp> app;
  std::unique_ptr<HttpClient> http;
};

}  // namespace startle::test
