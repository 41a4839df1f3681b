// REST routes against an in-process server with the test controller: control, scenarios
// (JSON and multipart uploads), sessions grouping trials, config updates, state.
#include <gtest/gtest.h>

#include <fstream>

#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using verb = beast::http::verb;
using namespace std::chrono_literals;

TEST(Api, ControlRoutesDriveTheController) {
  ServerFixture f("api-control");
  const auto A = HttpClient::auth(f.token());
  EXPECT_EQ(f.http->request(verb::post, "/api/control/arm").status, 401);
  auto arm = f.http->request(verb::post, "/api/control/arm", "", "", A);
  ASSERT_EQ(arm.status, 200) << arm.body;
  EXPECT_EQ(arm.json()["state"]["armed"], true);
  EXPECT_EQ(f.http->get("/api/state").json()["controller"]["state"], "armed");
  EXPECT_EQ(f.http->request(verb::post, "/api/control/disarm", "", "", A).json()["state"]["armed"], false);
  auto fixed = f.http->put_json("/api/control/fear_class", {{"mode", "fixed"}, {"class", "step_back"}}, f.token());
  ASSERT_EQ(fixed.status, 200) << fixed.body;
  EXPECT_EQ(fixed.json()["state"]["fixed_class"], "step_back");
  EXPECT_EQ(f.http->put_json("/api/control/fear_class", {{"mode", "fixed"}, {"class", "dance"}}, f.token()).status, 400);
  EXPECT_EQ(f.http->put_json("/api/control/fear_class", {{"mode", "sometimes"}}, f.token()).status, 400);
  EXPECT_EQ(f.http->put_json("/api/control/fear_class", {{"mode", "per_sound"}, {"per_sound", {{"siren", "cover_face"}}}},
                             f.token()).status, 200);
  EXPECT_EQ(f.http->put_json("/api/control/sensitivity", {{"value", 0.8}}, f.token()).json()["state"]["sensitivity"], 0.8);
  EXPECT_EQ(f.http->put_json("/api/control/sensitivity", {{"value", 1.5}}, f.token()).status, 400);
  EXPECT_EQ(f.http->put_json("/api/control/sensitivity", {{"value", "high"}}, f.token()).status, 400);

  auto ws = f.ws();
  auto run = f.http->post_json("/api/scenarios/window_right/run", json::object(), f.token());
  ASSERT_EQ(run.status, 202);
  ASSERT_TRUE(ws->read_type("trial_started", 20s));
  auto stop = f.http->post_json("/api/control/estop", json::object(), f.token());
  EXPECT_EQ(stop.status, 200);
  auto done = ws->read_type("trial_done", 20s);
  (void)done;  // the trial may already have completed; either way it ended
  auto t = f.http->get("/api/trials/" + run.json()["trial_id"].get<std::string>());
  ASSERT_EQ(t.status, 200);
  EXPECT_NE(t.json()["status"], "running");
}

TEST(Api, WithoutAControllerControlAnswers503) {
  ServerFixture f("api-nocontroller", {}, false);
  auto r = f.http->request(verb::post, "/api/control/arm", "", "", HttpClient::auth(f.token()));
  EXPECT_EQ(r.status, 503);
  EXPECT_TRUE(r.is_json_error());
  EXPECT_EQ(f.http->post_json("/api/scenarios/dog_left/run", json::object(), f.token()).status, 503);
  EXPECT_EQ(f.http->get("/api/state").json()["controller"], nullptr);
  EXPECT_EQ(f.http->get("/api/health").json()["controller"], false);
}

TEST(Api, ScenarioLibraryCrudWithUploads) {
  ServerFixture f("api-scenarios");
  auto list = f.http->get("/api/scenarios").json()["scenarios"];
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["name"], "dog_left");
  EXPECT_EQ(list[0]["source"], "builtin");
  EXPECT_EQ(f.http->get("/api/scenarios/dog_left").json()["scenario"]["azimuth_deg"], 60);

  MultipartBuilder mp;
  mp.field("scenario", R"({"sound": {"file": "bang.wav", "class": "dog_bark", "azimuth_deg": 30},
                          "scene": {"objects": [{"photo": "cat.jpg", "object": "dog", "azimuth_deg": 30}]},
                          "expected_verdict": "dog"})")
      .file("sound", "bang.wav", "audio/wav", "RIFF-bang")
      .file("photo", "cat.jpg", "image/jpeg", "\xff\xd8jpeg\xff\xd9");
  auto [body, type] = mp.finish();
  const auto A = HttpClient::auth(f.token());
  auto created = f.http->request(verb::put, "/api/scenarios/my_cat", body, type, A);
  ASSERT_EQ(created.status, 201) << created.body;
  EXPECT_EQ(created.json()["source"], "user");
  EXPECT_EQ(created.json()["files"].size(), 2u);
  auto photo = f.http->get("/api/scenarios/my_cat/files/cat.jpg");
  EXPECT_EQ(photo.status, 200);
  EXPECT_EQ(photo.body, "\xff\xd8jpeg\xff\xd9");
  EXPECT_EQ(photo.header("content-type"), "image/jpeg");
  // Updating with JSON only keeps the uploaded files.
  auto updated = f.http->put_json("/api/scenarios/my_cat",
                                  {{"sound", {{"file", "bang.wav"}, {"class", "dog_bark"}, {"azimuth_deg", 45}}},
                                   {"scene", {{"objects", json::array()}}}, {"expected_verdict", "not in view"}},
                                  f.token());
  EXPECT_EQ(updated.status, 200) << updated.body;
  EXPECT_EQ(f.http->get("/api/scenarios/my_cat").json()["scenario"]["sound"]["azimuth_deg"], 45);
  EXPECT_EQ(f.http->get("/api/scenarios").json()["scenarios"].size(), 3u);

  auto ws = f.ws();
  auto run = f.http->post_json("/api/scenarios/my_cat/run", {{"seed", 3}}, f.token());
  ASSERT_EQ(run.status, 202);
  auto started = ws->read_type("trial_started", 20s);
  ASSERT_TRUE(started);
  EXPECT_EQ((*started)["scenario"], "my_cat");
  EXPECT_EQ((*started)["seed"], 3);
  ASSERT_TRUE(ws->read_type("trial_done", 20s));

  EXPECT_EQ(f.http->put_json("/api/scenarios/dog_left", json::object(), f.token()).status, 409);
  EXPECT_EQ(f.http->request(verb::delete_, "/api/scenarios/dog_left", "", "", A).status, 409);
  EXPECT_EQ(f.http->request(verb::delete_, "/api/scenarios/my_cat", "", "", A).status, 200);
  EXPECT_EQ(f.http->get("/api/scenarios/my_cat").status, 404);
}

TEST(Api, SessionsGroupTrials) {
  ServerFixture f("api-sessions");
  auto s = f.http->post_json("/api/sessions", {{"participant", "P07"}, {"condition", "robot"}, {"metadata", {{"age", 24}}}},
                             f.token());
  ASSERT_EQ(s.status, 201) << s.body;
  const std::string id = s.json()["id"];
  EXPECT_EQ(s.json()["active"], true);
  EXPECT_EQ(f.http->get("/api/state").json()["active_session"], id);

  auto ws = f.ws();
  auto run = f.http->post_json("/api/scenarios/dog_left/run", json::object(), f.token());
  ASSERT_EQ(run.status, 202);
  ASSERT_TRUE(ws->read_type("trial_done", 20s));
  const std::string trial = run.json()["trial_id"];

  auto got = f.http->get("/api/sessions/" + id).json();
  ASSERT_EQ(got["trials"].size(), 1u);
  EXPECT_EQ(got["trials"][0]["id"], trial);
  EXPECT_EQ(f.http->get("/api/trials?session=" + id).json()["total"], 1);
  EXPECT_EQ(f.http->post_json("/api/sessions/" + id + "/surveys", {{"answers", {{"humanlike", 4}}}, {"trial_id", trial}},
                              f.token()).status, 201);
  EXPECT_EQ(f.http->put_json("/api/sessions/" + id, {{"notes", "calm"}}, f.token()).json()["notes"], "calm");
  EXPECT_EQ(f.http->post_json("/api/sessions/" + id + "/end", json::object(), f.token()).status, 200);
  EXPECT_EQ(f.http->get("/api/state").json()["active_session"], nullptr);
  EXPECT_EQ(f.http->post_json("/api/sessions/" + id + "/activate", json::object(), f.token()).status, 409);
  auto other = f.http->post_json("/api/sessions", {{"participant", "P08"}, {"activate", false}}, f.token()).json();
  EXPECT_EQ(other["active"], false);
  EXPECT_EQ(f.http->get("/api/sessions").json()["sessions"].size(), 2u);
}

TEST(Api, ConfigUpdatesAreValidatedAndSaved) {
  ServerFixture f("api-config", {{"operator_token", "configured-token-42"}});
  EXPECT_EQ(f.token(), "configured-token-42");
  auto cfg = f.http->get("/api/config").json();
  EXPECT_EQ(cfg["config"]["server"]["operator_token"], "(set)");  // never sent back
  auto ok = f.http->put_json("/api/config", {{"log", {{"level", "debug"}}}}, f.token());
  ASSERT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(ok.json()["restart_required"], true);
  std::ifstream in(f.dir / "data" / "config.json");
  json saved = json::parse(in);
  EXPECT_EQ(saved["log"]["level"], "debug");
  auto bad = f.http->put_json("/api/config", {{"log", {{"level", "loud"}}}}, f.token());
  EXPECT_EQ(bad.status, 422);
  EXPECT_TRUE(bad.is_json_error());
}

TEST(Api, HeadAnswersWithoutABody) {
  ServerFixture f("api-head");
  auto r = f.http->request(verb::head, "/api/health");
  EXPECT_EQ(r.status, 200);
  EXPECT_TRUE(r.body.empty());
}

}  // namespace
}  // namespace startle::test
