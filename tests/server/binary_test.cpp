// The real `startle serve` over real sockets: token handling, ≥ 30 bad requests each answered
// with the right 4xx JSON error while the server stays up, static files (MIME, ETag, ranges,
// traversal), the WebSocket endpoint, graceful SIGTERM, and kill -9 + restart integrity.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <iostream>
#include <thread>

#include "tests/support/http_client.hpp"
#include "tests/support/server_process.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using verb = beast::http::verb;

struct Site {
  std::filesystem::path dir, data, web;
};

Site make_site(const std::string& name) {
  Site s{scratch_dir(name), {}, {}};
  s.data = s.dir / "data";
  s.web = s.dir / "web";
  std::filesystem::create_directories(s.web / "assets");
  std::ofstream(s.web / "index.html") << "<!doctype html><title>startle</title>";
  std::ofstream(s.web / "assets" / "app.wasm", std::ios::binary) << std::string("\0asm\1\0\0\0", 8);
  std::ofstream(s.web / "assets" / "clip.webm", std::ios::binary) << std::string(1000, 'v');
  return s;
}

// Tests that do not run trials serve without the fear module (no models to load, no robot).
std::vector<std::string> serve_args(const Site& s, bool fear = false) {
  std::vector<std::string> a = {"--set", "server.data_dir=" + s.data.string(), "--set", "server.web_root=" + s.web.string(),
                                "--set", "server.max_body_bytes=65536", "--set", "log.level=warn",
                                "--set", "sim.speech_dir=" + (s.dir / "speech").string()};
  if (!fear) a.push_back("--no-fear");
  return a;
}

std::string read_token(const Site& s) {
  std::ifstream in(s.data / "operator_token");
  std::string t;
  std::getline(in, t);
  return t;
}

TEST(Binary, GeneratesTheTokenOnceAndKeepsIt) {
  const auto site = make_site("bin-token");
  std::string token;
  {
    ServerProcess p(site.dir, serve_args(site));
    token = read_token(site);
    ASSERT_GE(token.size(), 32u);
    EXPECT_NE(p.stdout_text().find(token), std::string::npos);  // printed at first start
    struct stat st{};
    ASSERT_EQ(::stat((site.data / "operator_token").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600);
    HttpClient c(p.host(), p.port());
    EXPECT_EQ(c.get("/api/auth", HttpClient::auth(token)).status, 200);
    EXPECT_EQ(p.kill(SIGTERM), 0);
  }
  ServerProcess again(site.dir, serve_args(site));
  EXPECT_EQ(read_token(site), token);
  EXPECT_EQ(again.stdout_text().find(token), std::string::npos);  // not printed again
  HttpClient c(again.host(), again.port());
  EXPECT_EQ(c.get("/api/auth", HttpClient::auth(token)).status, 200);
  EXPECT_EQ(c.get("/api/auth", HttpClient::auth("x" + token.substr(1))).status, 401);
  // From the environment instead.
  EXPECT_EQ(again.kill(SIGTERM), 0);
  ::setenv("STARTLE_TOKEN", "env-token-123456", 1);
  ServerProcess env(site.dir, serve_args(site));
  ::unsetenv("STARTLE_TOKEN");
  HttpClient e(env.host(), env.port());
  EXPECT_EQ(e.get("/api/auth", HttpClient::auth("env-token-123456")).status, 200);
  EXPECT_EQ(e.get("/api/auth", HttpClient::auth(token)).status, 401);
}

struct BadCase {
  std::string name;
  verb method;
  std::string target;
  std::string body;
  std::string content_type;
  std::map<std::string, std::string> headers;
  int status;
};

TEST(Binary, BadRequestsGetJsonErrorsAndTheServerStaysUp) {
  const auto site = make_site("bin-bad");
  ServerProcess p(site.dir, serve_args(site, true));
  HttpClient c(p.host(), p.port());
  const std::string token = read_token(site);
  const auto A = HttpClient::auth(token);
  const std::string session = c.post_json("/api/sessions", {{"participant", "P1"}}, token).json()["id"];
  MultipartBuilder no_scenario;
  no_scenario.file("sound", "a.wav", "audio/wav", "RIFF....");
  MultipartBuilder no_sound;
  no_sound.field("azimuth_deg", "10");
  MultipartBuilder far;
  far.file("sound", "a.wav", "audio/wav", "RIFF....").field("azimuth_deg", "999");
  MultipartBuilder dangling;
  dangling.field("scenario", R"({"sound": {"file": "missing.wav", "class": "dog_bark", "azimuth_deg": 0},
                                 "scene": {"objects": []}, "expected_verdict": "not in view"})");
  const auto [ns_body, ns_type] = no_scenario.finish();
  const auto [nsd_body, nsd_type] = no_sound.finish();
  const auto [far_body, far_type] = far.finish();
  const auto [dang_body, dang_type] = dangling.finish();
  const std::string J = "application/json";

  std::vector<BadCase> cases = {
      {"unknown api route", verb::get, "/api/nope", "", "", {}, 404},
      {"bare /api", verb::get, "/api", "", "", {}, 404},
      {"wrong method", verb::delete_, "/api/health", "", "", {}, 405},
      {"unknown static file", verb::get, "/missing.js", "", "", {}, 404},
      {"malformed JSON", verb::post, "/api/sessions", "{\"participant\": ", J, A, 400},
      {"JSON array body", verb::post, "/api/sessions", "[1,2]", J, A, 400},
      {"wrong field type", verb::post, "/api/sessions", R"({"participant": 5})", J, A, 400},
      {"metadata not object", verb::post, "/api/sessions", R"({"metadata": "x"})", J, A, 400},
      {"activate not boolean", verb::post, "/api/sessions", R"({"activate": "yes"})", J, A, 400},
      {"wrong content type", verb::post, "/api/sessions", "participant=P", "text/plain", A, 415},
      {"missing token", verb::post, "/api/sessions", "{}", J, {}, 401},
      {"wrong token", verb::post, "/api/sessions", "{}", J, HttpClient::auth("not-the-token"), 401},
      {"config without token", verb::put, "/api/config", R"({"log": {"level": "debug"}})", J, {}, 401},
      {"config unknown key", verb::put, "/api/config", R"({"server": {"nope": 1}})", J, A, 422},
      {"config wrong type", verb::put, "/api/config", R"({"server": {"port": "x"}})", J, A, 422},
      {"config malformed", verb::put, "/api/config", "{", J, A, 400},
      {"limit not integer", verb::get, "/api/trials?limit=abc", "", "", {}, 400},
      {"limit out of range", verb::get, "/api/trials?limit=0", "", "", {}, 400},
      {"unknown filter", verb::get, "/api/trials?colour=red", "", "", {}, 400},
      {"bad query escape", verb::get, "/api/trials?session=%zz", "", "", {}, 400},
      {"unknown trial", verb::get, "/api/trials/t-missing", "", "", {}, 404},
      {"media traversal", verb::get, "/api/trials/t-1/media/..%2f..%2fstartle.db", "", "", {}, 400},
      {"unknown session", verb::get, "/api/sessions/s-missing", "", "", {}, 404},
      {"end unknown session", verb::post, "/api/sessions/s-missing/end", "", "", A, 404},
      {"session update not object", verb::put, "/api/sessions/" + session, "42", J, A, 400},
      {"survey without answers", verb::post, "/api/sessions/" + session + "/surveys", R"({"trial_id": 3})", J, A, 400},
      {"bad scenario name", verb::put, "/api/scenarios/Bad%20Name", "{}", J, A, 400},
      {"scenario not object", verb::put, "/api/scenarios/ok", "[]", J, A, 400},
      {"scenario dangling file", verb::put, "/api/scenarios/ok", dang_body, dang_type, A, 400},
      {"scenario unknown sound class", verb::put, "/api/scenarios/ok",
       R"({"sound": {"file": "/x.wav", "class": "banana", "azimuth_deg": 0}, "scene": {"objects": []}, "expected_verdict": "not in view"})",
       J, A, 422},
      {"scenario not a scenario", verb::put, "/api/scenarios/ok", R"({"sound": "missing.wav"})", J, A, 422},
      {"multipart without scenario", verb::put, "/api/scenarios/ok", ns_body, ns_type, A, 400},
      {"multipart bad boundary", verb::put, "/api/scenarios/ok", "garbage", "multipart/form-data; boundary=zz", A, 400},
      {"unknown scenario", verb::get, "/api/scenarios/none", "", "", {}, 404},
      {"delete unknown scenario", verb::delete_, "/api/scenarios/none", "", "", A, 404},
      {"run unknown scenario", verb::post, "/api/scenarios/none/run", "", "", A, 404},
      {"run with bad seed", verb::post, "/api/scenarios/none/run", R"({"seed": -1})", J, A, 400},
      {"trigger without token", verb::post, "/api/trigger", nsd_body, nsd_type, {}, 401},
      {"trigger without sound", verb::post, "/api/trigger", nsd_body, nsd_type, A, 400},
      {"trigger azimuth out of range", verb::post, "/api/trigger", far_body, far_type, A, 400},
      {"trigger wrong content type", verb::post, "/api/trigger", "x", "text/plain", A, 415},
      {"sensitivity malformed", verb::put, "/api/control/sensitivity", "{", J, A, 400},
      {"control without token", verb::post, "/api/control/arm", "", "", {}, 401},
      {"body too large", verb::post, "/api/sessions", std::string(70000, ' '), J, A, 413},
      {"path traversal", verb::get, "/../../etc/passwd", "", "", {}, 400},
      {"encoded traversal", verb::get, "/%2e%2e/%2e%2e/etc/passwd", "", "", {}, 400},
      {"bad percent escape in path", verb::get, "/index%zz.html", "", "", {}, 400},
      {"range beyond the end", verb::get, "/index.html", "", "", {{"Range", "bytes=999999-"}}, 416},
      {"range reversed", verb::get, "/index.html", "", "", {{"Range", "bytes=5-2"}}, 416},
      {"range unit", verb::get, "/index.html", "", "", {{"Range", "lines=0-1"}}, 416},
      {"range multi", verb::get, "/index.html", "", "", {{"Range", "bytes=0-1,3-4"}}, 416},
      {"range garbage", verb::get, "/index.html", "", "", {{"Range", "bytes=a-b"}}, 416},
      {"ws without upgrade", verb::get, "/ws", "", "", {}, 426},
      {"auth check without token", verb::get, "/api/auth", "", "", {}, 401},
  };
  ASSERT_GE(cases.size(), 30u);
  // With the fear module running, control requests get its real answers.
  const bool controller = c.get("/api/health").json()["controller"] == true;
  std::string busy_trial;
  if (controller) {
    MultipartBuilder undecodable;
    undecodable.file("sound", "a.wav", "audio/wav", "RIFF....not audio").field("azimuth_deg", "10");
    const auto [und_body, und_type] = undecodable.finish();
    const std::vector<BadCase> control_cases = {
        {"stop without token", verb::post, "/api/control/stop", "", "", {}, 401},
        {"estop wrong token", verb::post, "/api/control/estop", "", "", HttpClient::auth("nope"), 401},
        {"fear class without token", verb::put, "/api/control/fear_class", R"({"mode": "random"})", J, {}, 401},
        {"fear class unknown mode", verb::put, "/api/control/fear_class", R"({"mode": "loud"})", J, A, 400},
        {"fear class unknown class", verb::put, "/api/control/fear_class", R"({"mode": "fixed", "class": "dance"})", J, A, 400},
        {"fear class per_sound not object", verb::put, "/api/control/fear_class", R"({"mode": "per_sound", "per_sound": 3})", J, A, 400},
        {"sensitivity out of range", verb::put, "/api/control/sensitivity", R"({"value": 2})", J, A, 400},
        {"sensitivity wrong type", verb::put, "/api/control/sensitivity", R"({"value": "high"})", J, A, 400},
        {"trigger undecodable sound", verb::post, "/api/trigger", und_body, und_type, A, 400},
        {"run without token", verb::post, "/api/scenarios/dog_bark/run", "", "", {}, 401},
    };
    cases.insert(cases.end(), control_cases.begin(), control_cases.end());
    // A second run while one is running is refused as busy.
    auto run = c.post_json("/api/scenarios/dog_bark/run", {{"seed", 1}}, token);
    if (run.status == 202) {
      busy_trial = run.json()["trial_id"];
      cases.push_back({"run while busy", verb::post, "/api/scenarios/dog_bark/run", "", "", A, 409});
      cases.push_back({"trigger while busy", verb::post, "/api/trigger?azimuth_deg=5", std::string(4, '\0'),
                       "audio/wav", A, 400});  // undecodable: refused before the busy check
    } else {
      ADD_FAILURE() << "could not start a trial: " << run.body;
    }
  } else {
    std::cout << "[ NOTE ] the fear module is not available here (models missing?): control cases skipped\n";
  }
  for (const auto& k : cases) {
    HttpResult r;
    try {
      r = c.request(k.method, k.target, k.body, k.content_type, k.headers);
    } catch (const std::exception& e) {
      ADD_FAILURE() << k.name << ": " << e.what();
      continue;
    }
    EXPECT_EQ(r.status, k.status) << k.name << ": " << r.body;
    EXPECT_TRUE(r.is_json_error()) << k.name << ": " << r.body;
    EXPECT_EQ(r.header("content-type"), "application/json") << k.name;
  }
  // Requests that cannot be parsed at all, and WebSocket upgrades that are refused.
  auto garbage = c.raw("GARBAGE\r\n\r\n");
  EXPECT_EQ(garbage.status, 400);
  EXPECT_TRUE(garbage.is_json_error());
  auto big_header = c.raw("GET /api/health HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(70000, 'h') + "\r\n\r\n");
  EXPECT_EQ(big_header.status, 431);
  EXPECT_TRUE(big_header.is_json_error());
  EXPECT_EQ(ws_upgrade_status(p.host(), p.port(), "/ws", {{"Origin", "http://evil.example"}}), 403);
  EXPECT_EQ(ws_upgrade_status(p.host(), p.port(), "/ws", {{"Authorization", "Bearer wrong-token"}}), 401);
  EXPECT_EQ(ws_upgrade_status(p.host(), p.port(), "/other", {}), 404);
  if (controller) {
    // The busy trial is stopped; it ends aborted by the operator, and control works again.
    auto stop = c.request(verb::post, "/api/control/stop", "", "", A);
    EXPECT_EQ(stop.status, 200) << stop.body;
    json t;
    for (int i = 0; i < 600; ++i) {
      t = c.get("/api/trials/" + busy_trial).json();
      if (t.value("status", "") == "aborted") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_EQ(t["status"], "aborted") << t.dump();
    EXPECT_EQ(t["abort_reason"], "operator stop");
    EXPECT_EQ(c.request(verb::post, "/api/control/arm", "", "", A).status, 200);
  }

  EXPECT_TRUE(p.running());
  EXPECT_EQ(c.get("/api/health").status, 200);
  EXPECT_EQ(p.kill(SIGTERM), 0);
}

TEST(Binary, StaticFilesMimeEtagAndRanges) {
  const auto site = make_site("bin-static");
  ServerProcess p(site.dir, serve_args(site));
  HttpClient c(p.host(), p.port());
  auto index = c.get("/");
  ASSERT_EQ(index.status, 200);
  EXPECT_EQ(index.header("content-type"), "text/html; charset=utf-8");
  EXPECT_EQ(c.get("/", {{"If-None-Match", index.header("etag")}}).status, 304);
  auto wasm = c.get("/assets/app.wasm");
  EXPECT_EQ(wasm.header("content-type"), "application/wasm");
  EXPECT_EQ(wasm.body.size(), 8u);
  auto tail = c.get("/assets/clip.webm", {{"Range", "bytes=-10"}});
  EXPECT_EQ(tail.status, 206);
  EXPECT_EQ(tail.body, std::string(10, 'v'));
  EXPECT_EQ(tail.header("content-range"), "bytes 990-999/1000");
  auto stale = c.get("/assets/clip.webm", {{"Range", "bytes=0-9"}, {"If-Range", "\"old\""}});
  EXPECT_EQ(stale.status, 200);  // If-Range mismatch: the whole file
  EXPECT_EQ(stale.body.size(), 1000u);
  auto head = c.request(verb::head, "/assets/clip.webm");
  EXPECT_EQ(head.status, 200);
  EXPECT_EQ(head.header("content-length"), "1000");
  EXPECT_EQ(p.kill(SIGTERM), 0);
}

TEST(Binary, WebSocketEndpointAnswersOverRealSockets) {
  const auto site = make_site("bin-ws");
  ServerProcess p(site.dir, serve_args(site));
  WsClient ws(p.host(), p.port());
  ws.send_json({{"type", "subscribe"}, {"topics", {"trial", "frames", "audio_level", "joints", "state"}}});
  auto sub = ws.read_type("subscribed");
  ASSERT_TRUE(sub);
  EXPECT_EQ((*sub)["topics"].size(), 5u);
  ws.send_json({{"type", "ping"}, {"t", 1}});
  EXPECT_TRUE(ws.read_type("pong"));
  ws.send_json({{"type", "control"}, {"action", "arm"}});
  auto e = ws.read_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ((*e)["detail"]["status"], 401);
  HttpClient c(p.host(), p.port());
  EXPECT_EQ(c.get("/api/clients").json()["clients"].size(), 1u);
  EXPECT_EQ(p.kill(SIGTERM), 0);  // graceful even with a client connected
  EXPECT_FALSE(ws.read(std::chrono::seconds(5)));
  EXPECT_TRUE(ws.closed());
}

TEST(Binary, DocumentedRoutesAllExistOnTheRunningServer) {
  const auto site = make_site("bin-openapi");
  ServerProcess p(site.dir, serve_args(site));
  HttpClient c(p.host(), p.port());
  const auto doc = c.get("/api/openapi.json").json();
  int checked = 0;
  for (auto it = doc["paths"].begin(); it != doc["paths"].end(); ++it) {
    std::string target = it.key();
    for (const char* param : {"{name}", "{id}", "{file}"})
      for (auto pos = target.find(param); pos != std::string::npos; pos = target.find(param))
        target.replace(pos, std::string(param).size(), "x1");
    for (auto op = it.value().begin(); op != it.value().end(); ++op) {
      const auto method = beast::http::string_to_verb(
          [&] { std::string m = op.key(); for (auto& ch : m) ch = static_cast<char>(std::toupper(ch)); return m; }());
      auto r = c.request(method, target);  // no token: 401, or a 404 about the resource
      const auto body = nlohmann::json::parse(r.body, nullptr, false);
      const bool no_route = r.status == 404 && body.is_object() && body.value("error", "") == "no such route";
      EXPECT_FALSE(no_route || r.status == 405) << op.key() << " " << it.key() << " -> " << r.status;
      ++checked;
    }
  }
  EXPECT_GE(checked, 30);
}

TEST(Binary, KillDashNineThenRestartKeepsEverythingCommitted) {
  const auto site = make_site("bin-kill9");
  std::vector<std::string> ids;
  {
    ServerProcess p(site.dir, serve_args(site));
    HttpClient c(p.host(), p.port());
    const std::string token = read_token(site);
    for (int i = 0; i < 5; ++i) {
      auto r = c.post_json("/api/sessions", {{"participant", "P" + std::to_string(i)}, {"condition", "kill9"}}, token);
      ASSERT_EQ(r.status, 201);
      ids.push_back(r.json()["id"]);
      ASSERT_EQ(c.post_json("/api/sessions/" + ids.back() + "/surveys", {{"answers", {{"fear", i}}}}, token).status, 201);
    }
    EXPECT_EQ(p.kill(SIGKILL), 128 + SIGKILL);
  }
  ServerProcess p(site.dir, serve_args(site));
  HttpClient c(p.host(), p.port());
  auto list = c.get("/api/sessions").json()["sessions"];
  EXPECT_EQ(list.size(), ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto s = c.get("/api/sessions/" + ids[i], HttpClient::auth(read_token(site)));
    ASSERT_EQ(s.status, 200) << ids[i];
    EXPECT_EQ(s.json()["participant"], "P" + std::to_string(i));
    ASSERT_EQ(s.json()["surveys"].size(), 1u);
    EXPECT_EQ(s.json()["surveys"][0]["answers"]["fear"], static_cast<int>(i));
  }
  EXPECT_EQ(c.get("/api/health").json()["store_schema"], 2);
}

}  // namespace
}  // namespace startle::test
