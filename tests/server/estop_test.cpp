// The E-STOP latch: after POST /api/control/estop every run, trigger and arm — over REST and as
// /ws control messages — answers 423 with a JSON reason and starts nothing, until an operator's
// POST /api/control/reset; then they work again. Clients hear the latch change on the state
// topic, and a restarted server is still latched.
#include <gtest/gtest.h>

#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using verb = beast::http::verb;
using namespace std::chrono_literals;

HttpResult trigger(const HttpClient& http, const std::string& token) {
  MultipartBuilder mp;
  mp.file("sound", "bang.wav", "audio/wav", std::string("RIFF") + std::string(60, '\0')).field("azimuth_deg", "30");
  const auto [body, type] = mp.finish();
  return http.request(verb::post, "/api/trigger", body, type, HttpClient::auth(token));
}

// A refusal: 423, a JSON error that says why and how to reset, naming the refused action.
void expect_locked(const HttpResult& r, const std::string& action) {
  EXPECT_EQ(r.status, 423) << action << ": " << r.body;
  ASSERT_TRUE(r.is_json_error()) << r.body;
  const auto j = r.json();
  EXPECT_NE(j["error"].get<std::string>().find("E-STOP"), std::string::npos) << r.body;
  EXPECT_EQ(j["detail"]["latched"], true);
  EXPECT_EQ(j["detail"]["action"], action);
  EXPECT_EQ(j["detail"]["reason"], "emergency stop");
  EXPECT_TRUE(j["detail"]["since"].is_string());
  EXPECT_NE(j["detail"]["reset"].get<std::string>().find("/api/control/reset"), std::string::npos);
}

// The next reply to a /ws control message with this id.
json control_reply(WsClient& ws, const json& msg, int id) {
  json m = msg;
  m["type"] = "control";
  m["id"] = id;
  ws.send_json(m);
  for (int i = 0; i < 200; ++i) {
    auto r = ws.read(10s);
    if (!r) break;
    if (r->binary) continue;
    auto j = r->json();
    if (j.contains("id") && j["id"] == id) return j;
  }
  ADD_FAILURE() << "no reply to control message " << id;
  return {};
}

TEST(Estop, LatchesRunTriggerAndArmUntilReset) {
  ServerFixture f("estop-latch");
  const auto A = HttpClient::auth(f.token());
  auto ws = f.ws();
  ws->send_json({{"type", "auth"}, {"token", f.token()}});
  ASSERT_TRUE(ws->read_type("auth", 10s));
  ws->send_json({{"type", "subscribe"}, {"topics", {"trial", "state"}}});
  ASSERT_TRUE(ws->read_type("subscribed", 10s));

  ASSERT_EQ(f.http->request(verb::post, "/api/control/arm", "", "", A).status, 200);
  auto run = f.http->post_json("/api/scenarios/window_right/run", json::object(), f.token());
  ASSERT_EQ(run.status, 202) << run.body;
  EXPECT_EQ(f.http->get("/api/state").json()["estop"]["latched"], false);

  // E-STOP: latched at once, the running trial is aborted, the robot disarmed.
  EXPECT_EQ(f.http->request(verb::post, "/api/control/estop").status, 401);
  auto stop = f.http->post_json("/api/control/estop", json::object(), f.token());
  ASSERT_EQ(stop.status, 200) << stop.body;
  EXPECT_EQ(stop.json()["estop"]["latched"], true);
  EXPECT_EQ(stop.json()["state"]["armed"], false);
  bool heard_latch = false;
  for (int i = 0; i < 50 && !heard_latch; ++i) {
    auto m = ws->read_type("state", 10s);
    ASSERT_TRUE(m) << "a state message with the latch";
    heard_latch = m->contains("estop") && (*m)["estop"]["latched"] == true;
  }
  EXPECT_TRUE(heard_latch);
  const int started = f.controller->trials_started();
  const auto st = f.http->get("/api/state").json();
  EXPECT_EQ(st["estop"]["latched"], true);
  EXPECT_EQ(st["estop"]["reason"], "emergency stop");
  EXPECT_EQ(st["controller"]["armed"], false);

  // Everything that could move the robot is refused, REST and /ws alike, and nothing starts.
  for (int round = 0; round < 2; ++round) {  // and it stays so: refusing does not use the latch up
    expect_locked(f.http->post_json("/api/scenarios/window_right/run", {{"seed", 5}}, f.token()), "run");
    expect_locked(trigger(*f.http, f.token()), "trigger");
    expect_locked(f.http->request(verb::post, "/api/control/arm", "", "", A), "arm");
  }
  auto ws_run = control_reply(*ws, {{"action", "run"}, {"scenario", "dog_left"}}, 1);
  EXPECT_EQ(ws_run["type"], "error") << ws_run.dump();
  EXPECT_EQ(ws_run["detail"]["status"], 423) << ws_run.dump();
  EXPECT_EQ(ws_run["detail"]["detail"]["action"], "run");
  auto ws_arm = control_reply(*ws, {{"action", "arm"}}, 2);
  EXPECT_EQ(ws_arm["detail"]["status"], 423) << ws_arm.dump();
  EXPECT_EQ(f.controller->trials_started(), started);
  EXPECT_EQ(f.http->get("/api/state").json()["controller"]["armed"], false);
  // Making things safer is never refused.
  EXPECT_EQ(f.http->request(verb::post, "/api/control/stop", "", "", A).status, 200);
  EXPECT_EQ(f.http->request(verb::post, "/api/control/disarm", "", "", A).status, 200);
  EXPECT_EQ(f.http->post_json("/api/control/estop", json::object(), f.token()).status, 200);

  // Reset needs the operator; then run, trigger and arm work again.
  EXPECT_EQ(f.http->request(verb::post, "/api/control/reset").status, 401);
  EXPECT_EQ(f.http->request(verb::post, "/api/control/reset", "", "", HttpClient::auth("wrong")).status, 401);
  EXPECT_EQ(f.http->get("/api/state").json()["estop"]["latched"], true);
  auto reset = f.http->request(verb::post, "/api/control/reset", "", "", A);
  ASSERT_EQ(reset.status, 200) << reset.body;
  EXPECT_EQ(reset.json()["estop"]["latched"], false);
  EXPECT_EQ(reset.json()["was_latched"], true);
  EXPECT_EQ(reset.json()["state"]["armed"], false) << "reset does not re-arm";
  EXPECT_EQ(f.http->get("/api/state").json()["estop"]["latched"], false);

  auto wait_idle = [&] {
    for (int i = 0; i < 400 && !f.http->get("/api/state").json()["controller"]["trial"].is_null(); ++i)
      std::this_thread::sleep_for(10ms);
  };
  wait_idle();
  auto again = f.http->post_json("/api/scenarios/window_right/run", json::object(), f.token());
  EXPECT_EQ(again.status, 202) << again.body;
  ASSERT_TRUE(ws->read_type("trial_done", 20s));
  wait_idle();
  auto trig = trigger(*f.http, f.token());
  EXPECT_EQ(trig.status, 202) << trig.body;
  ASSERT_TRUE(ws->read_type("trial_done", 20s));
  wait_idle();
  auto ws_again = control_reply(*ws, {{"action", "run"}, {"scenario", "dog_left"}}, 3);
  EXPECT_EQ(ws_again["type"], "control_result") << ws_again.dump();
  EXPECT_EQ(f.controller->trials_started(), started + 3);
  EXPECT_EQ(f.http->request(verb::post, "/api/control/arm", "", "", A).json()["state"]["armed"], true);
}

TEST(Estop, ARestartedServerIsStillLatched) {
  ServerFixture f("estop-restart");
  ASSERT_EQ(f.http->post_json("/api/control/estop", {{"reason", "hand in the workspace"}}, f.token()).status, 200);
  EXPECT_TRUE(std::filesystem::exists(f.dir / "data" / "estop.json"));
  f.app->stop();
  f.app.reset();
  server::ServerAppOptions o;
  o.scenarios_dir = f.dir / "scenarios";
  f.app = std::make_unique<server::ServerApp>(test_config(f.dir), f.bus, f.controller.get(), o);
  f.app->start();
  HttpClient http("127.0.0.1", f.app->port());
  const auto st = http.get("/api/state").json();
  EXPECT_EQ(st["estop"]["latched"], true);
  EXPECT_EQ(st["estop"]["reason"], "hand in the workspace");
  auto arm = http.request(verb::post, "/api/control/arm", "", "", HttpClient::auth(f.token()));
  EXPECT_EQ(arm.status, 423) << arm.body;
  EXPECT_EQ(http.post_json("/api/scenarios/dog_left/run", json::object(), f.token()).status, 423);
  ASSERT_EQ(http.request(verb::post, "/api/control/reset", "", "", HttpClient::auth(f.token())).status, 200);
  EXPECT_FALSE(std::filesystem::exists(f.dir / "data" / "estop.json"));
  EXPECT_EQ(http.request(verb::post, "/api/control/arm", "", "", HttpClient::auth(f.token())).status, 200);
}

TEST(Estop, LatchesEvenWithoutAController) {
  ServerFixture f("estop-nocontroller", {}, false);
  auto stop = f.http->post_json("/api/control/estop", json::object(), f.token());
  ASSERT_EQ(stop.status, 200) << stop.body;
  EXPECT_TRUE(stop.json()["state"].is_null());
  expect_locked(f.http->post_json("/api/scenarios/dog_left/run", json::object(), f.token()), "run");
  ASSERT_EQ(f.http->request(verb::post, "/api/control/reset", "", "", HttpClient::auth(f.token())).status, 200);
  EXPECT_EQ(f.http->post_json("/api/scenarios/dog_left/run", json::object(), f.token()).status, 503);
}

}  // namespace
}  // namespace startle::test
