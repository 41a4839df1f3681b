// Helpers for tests that run the real `startle serve` with the real fear module on SimRobot: a
// scratch site (data dir + web root), its operator token, a /ws client subscribed to trial
// events, and a skip when the models or the scenario's Debian sound and photos are missing.
#pragma once
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/config/config_loader.hpp"
#include "tests/support/shipped_detector.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_env.hpp"

namespace startle::test {

// Skips unless the models and the dog_bark scenario's sound and photos are on this machine.
#define STARTLE_REQUIRE_FEAR_MODULE()                                                                      \
  do {                                                                                                     \
    const auto cfg_ = config::load_config(config::default_config_path());                                  \
    STARTLE_REQUIRE_PATH(cfg_.at("sound.model").get<std::string>());                              \
    STARTLE_REQUIRE_PATH(cfg_.at("motion.models_dir").get<std::string>());                            \
    STARTLE_REQUIRE_PATH(startle::test::detector_model_file(cfg_.at("detector.model").get<std::string>())); \
    const auto doc_ = nlohmann::json::parse(std::ifstream(source_dir() / "config/scenarios/dog_bark.json")); \
    STARTLE_REQUIRE_PATH(doc_["sound"]["file"].get<std::string>());                                        \
    for (const auto& o : doc_["scene"]["objects"]) STARTLE_REQUIRE_PATH(o["photo"].get<std::string>());    \
  } while (0)

struct RealSite {
  std::filesystem::path dir, data;

  explicit RealSite(const std::string& name) : dir(scratch_dir(name)), data(dir / "data") {
    std::filesystem::create_directories(dir / "web");
    std::ofstream(dir / "web" / "index.html") << "<!doctype html><title>startle</title>";
  }
  // Only the data dir and web root are set: every other path takes its default.
  std::vector<std::string> args(const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> a = {"--set", "server.data_dir=" + data.string(), "--set",
                                  "server.web_root=" + (dir / "web").string(), "--set", "log.level=warn"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  std::string token() const {
    std::ifstream in(data / "operator_token");
    std::string t;
    std::getline(in, t);
    return t;
  }
};

inline std::unique_ptr<WsClient> subscribe_trials(const ServerProcess& p) {
  auto ws = std::make_unique<WsClient>(p.host(), p.port());
  ws->send_json({{"type", "subscribe"}, {"topics", {"trial", "state"}}});
  if (!ws->read_type("subscribed")) throw std::runtime_error("no subscribed reply");
  return ws;
}

// The next message of `type` for `trial` (nullopt on timeout).
inline std::optional<nlohmann::json> read_trial_event(WsClient& ws, const std::string& trial, const std::string& type,
                                                      std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto m = ws.read_type(type, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
    if (!m) return std::nullopt;
    if ((*m)["trial"] == trial) return m;
  }
  return std::nullopt;
}

// Waits until no trial is running or pending (the next run would be refused as busy).
inline void wait_idle(const HttpClient& c, std::chrono::seconds timeout = std::chrono::seconds(60)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto s = c.get("/api/state").json();
    if (s["controller"].is_object() && s["controller"]["trial"].is_null()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  throw std::runtime_error("the controller stayed busy");
}

}  // namespace startle::test
