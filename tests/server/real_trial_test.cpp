// The real `startle serve` with the real fear module on SimRobot, over real sockets: a default
// scenario run over REST streams its whole event sequence on /ws (binary frames decodable as
// JPEG), the stored trial matches what was streamed, an uploaded sound triggers a trial, control
// routes answer with real statuses, and kill -9 mid-trial keeps every completed trial intact.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/audio/audio_io.hpp"
#include "core/config/config_loader.hpp"
#include "tests/support/shipped_detector.hpp"
#include "core/store/store.hpp"
#include "server/ws/frame_header.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/server_process.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;
using verb = beast::http::verb;

constexpr const char* kScenario = "dog_bark";  // config/scenarios/dog_bark.json

struct Site {
  std::filesystem::path dir, data;
};

// Skips unless the models and the scenario's Debian sound and photos are on this machine.
#define REQUIRE_FEAR_MODULE()                                                                     \
  do {                                                                                            \
    const auto cfg = config::load_config(config::default_config_path());                          \
    STARTLE_REQUIRE_PATH(cfg.at("sound.model").get<std::string>());                      \
    STARTLE_REQUIRE_PATH(cfg.at("motion.models_dir").get<std::string>());                    \
    STARTLE_REQUIRE_PATH(startle::test::detector_model_file(cfg.at("detector.model").get<std::string>())); /* made by scripts/setup.sh */ \
    const auto doc = json::parse(std::ifstream(source_dir() / "config/scenarios/dog_bark.json")); \
    STARTLE_REQUIRE_PATH(doc["sound"]["file"].get<std::string>());                                \
    for (const auto& o : doc["scene"]["objects"]) STARTLE_REQUIRE_PATH(o["photo"].get<std::string>()); \
  } while (0)

Site make_site(const std::string& name) {
  Site s{scratch_dir(name), {}};
  s.data = s.dir / "data";
  std::filesystem::create_directories(s.dir / "web");
  std::ofstream(s.dir / "web" / "index.html") << "<!doctype html><title>startle</title>";
  return s;
}

std::vector<std::string> serve_args(const Site& s) {
  return {"--set", "server.data_dir=" + s.data.string(), "--set", "server.web_root=" + (s.dir / "web").string(),
          "--set", "sim.speech_dir=" + (s.dir / "speech").string(), "--set", "pipeline.clip_dir=" + (s.dir / "clips").string(),
          "--set", "log.level=warn"};
}

std::string read_token(const Site& s) {
  std::ifstream in(s.data / "operator_token");
  std::string t;
  std::getline(in, t);
  return t;
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What /ws delivered for one trial.
struct Streamed {
  std::vector<json> events;                     // JSON messages of that trial, in arrival order
  std::map<std::uint64_t, std::string> jpegs;   // binary frames: frame id → JPEG bytes
  std::map<std::uint64_t, server::FrameHeader> headers;
  std::string end;                              // trial_done | trial_aborted | "" (timeout)
};

std::unique_ptr<WsClient> subscribe(const ServerProcess& p) {
  auto ws = std::make_unique<WsClient>(p.host(), p.port());
  ws->send_json({{"type", "subscribe"}, {"topics", {"trial", "frames", "joints", "state"}}});
  if (!ws->read_type("subscribed")) throw std::runtime_error("no subscribed reply");
  return ws;
}

// Reads until the trial ends (and its final state message arrives) or `timeout` passes.
Streamed collect(WsClient& ws, const std::string& trial, std::chrono::seconds timeout = 120s) {
  Streamed s;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool final_state = false;
  while (std::chrono::steady_clock::now() < deadline && !final_state) {
    auto m = ws.read(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
    if (!m) break;
    if (m->binary) {
      auto d = server::decode_frame(m->data);
      if (d.header.trial_id != trial) continue;
      s.jpegs[d.header.frame_id] = std::string(d.jpeg);
      s.headers[d.header.frame_id] = d.header;
      continue;
    }
    auto j = m->json();
    if (!j.contains("seq") || j["trial"] != trial) continue;
    s.events.push_back(j);
    const std::string type = j["type"];
    if (type == "trial_done" || type == "trial_aborted") s.end = type;
    if (!s.end.empty() && type == "state" && (j["state"] == "done" || j["state"] == "aborted")) final_state = true;
  }
  return s;
}

std::vector<json> of_type(const Streamed& s, const std::string& type) {
  std::vector<json> out;
  for (const auto& e : s.events)
    if (e["type"] == type) out.push_back(e);
  return out;
}

// The event payload as stored: the /ws message minus the envelope the hub adds.
json payload(json j) {
  for (const char* k : {"type", "trial", "t", "seq", "frame_id", "bytes"}) j.erase(k);
  return j;
}

// The EVENTS.md order of a completed trial, with the events that may float (motion_planned,
// sound_classes), the droppable joints and sounds ignored during the trial left out.
std::vector<std::string> spine(const Streamed& s) {
  std::vector<std::string> out;
  for (const auto& e : s.events) {
    const std::string type = e["type"];
    if (type == "motion_planned" || type == "sound_classes" || type == "joints") continue;
    if (type == "loud_sound" && e.value("ignored", false)) continue;
    out.push_back(type == "state" ? "state(" + e["state"].get<std::string>() + ")" : type);
  }
  return out;
}

const std::vector<std::string> kCompletedSpine = {
    "state(triggered)", "state(reacting)", "trial_started", "loud_sound", "state(capturing)", "frame", "frame", "frame",
    "state(deciding)", "detections", "detections", "detections", "scores", "verdict", "state(speaking)", "speech",
    "timings", "trial_done", "state(done)"};

std::size_t index_of(const Streamed& s, const std::string& type) {
  for (std::size_t i = 0; i < s.events.size(); ++i)
    if (s.events[i]["type"] == type && !(type == "loud_sound" && s.events[i].value("ignored", false))) return i;
  return s.events.size();
}

// Checks a streamed, completed trial against the REST record of the same trial.
void expect_stored_as_streamed(HttpClient& c, const std::string& trial, const Streamed& s) {
  auto r = c.get("/api/trials/" + trial);
  ASSERT_EQ(r.status, 200) << r.body;
  const json rec = r.json();
  EXPECT_EQ(rec["status"], "done");
  EXPECT_EQ(rec["scenario"], of_type(s, "trial_started").at(0)["scenario"]);
  EXPECT_EQ(rec["info"]["seed"], of_type(s, "trial_started").at(0)["seed"]);
  // Every streamed event is stored with the same seq, type and payload; every stored event that
  // is not droppable was streamed.
  std::map<std::int64_t, json> stored;
  for (const auto& e : rec["events"]) stored[e["seq"].get<std::int64_t>()] = e;
  std::set<std::int64_t> streamed_seqs;
  for (const auto& e : s.events) {
    const auto seq = e["seq"].get<std::int64_t>();
    streamed_seqs.insert(seq);
    ASSERT_TRUE(stored.count(seq)) << e.dump();
    EXPECT_EQ(stored[seq]["type"], e["type"]);
    EXPECT_NEAR(stored[seq]["t"].get<double>(), e["t"].get<double>(), 1e-6);
    EXPECT_EQ(stored[seq]["data"], payload(e)) << e["type"];
  }
  for (const auto& [seq, e] : stored)
    if (e["type"] != "joints") {
      EXPECT_TRUE(streamed_seqs.count(seq)) << "stored but not streamed: " << e.dump();
    }
  // Stage results, scores, verdict, timings.
  EXPECT_EQ(rec["scores"], payload(of_type(s, "scores").at(0)));
  EXPECT_EQ(rec["verdict"], of_type(s, "verdict").at(0)["verdict"]);
  EXPECT_EQ(rec["sentence"], of_type(s, "verdict").at(0)["sentence"]);
  EXPECT_EQ(rec["stages"]["loud_sound"], payload(s.events.at(index_of(s, "loud_sound"))));
  const json timings = payload(of_type(s, "timings").at(0));
  ASSERT_FALSE(rec["timings_ms"].empty());
  for (auto it = rec["timings_ms"].begin(); it != rec["timings_ms"].end(); ++it) {
    ASSERT_TRUE(timings.contains(it.key())) << it.key();
    EXPECT_NEAR(it.value().get<double>(), timings[it.key()].get<double>(), 1e-9) << it.key();
  }
  EXPECT_GE(rec["timings_ms"]["onset_to_first_command_ms"].get<double>(), 0.0);
  // Media: the three views are the streamed JPEGs byte for byte; the speech is a WAV.
  std::map<std::string, json> media;
  for (const auto& m : rec["media"]) media[m["name"]] = m;
  for (const auto& [id, h] : s.headers) {
    const std::string name = "view" + std::to_string(h.view) + ".jpg";
    ASSERT_TRUE(media.count(name)) << name;
    EXPECT_EQ(media[name]["mime"], "image/jpeg");
    auto img = c.get("/api/trials/" + trial + "/media/" + name);
    ASSERT_EQ(img.status, 200);
    EXPECT_EQ(img.body, s.jpegs.at(id)) << name;
  }
  ASSERT_TRUE(media.count("speech.wav"));
  auto wav = c.get("/api/trials/" + trial + "/media/speech.wav");
  ASSERT_EQ(wav.status, 200);
  EXPECT_EQ(wav.header("content-type"), "audio/wav");
  const auto speech = audio::decode_audio(wav.body);
  EXPECT_NEAR(speech.duration_s(), of_type(s, "speech").at(0)["duration_s"].get<double>(), 0.05);
}

// A completed trial's stream: the EVENTS.md sequence, binary frames decodable as JPEG, joints.
void expect_complete_stream(const Streamed& s, const std::string& trial) {
  ASSERT_EQ(s.end, "trial_done") << (s.events.empty() ? std::string("no events") : s.events.back().dump());
  EXPECT_EQ(spine(s), kCompletedSpine);
  const auto loud = index_of(s, "loud_sound");
  for (const char* floating : {"motion_planned", "sound_classes"}) {
    const auto i = index_of(s, floating);
    ASSERT_LT(i, s.events.size()) << floating;
    EXPECT_GT(i, loud) << floating;
  }
  EXPECT_LT(index_of(s, "sound_classes"), index_of(s, "scores"));
  EXPECT_FALSE(of_type(s, "joints").empty());
  std::int64_t last_seq = 0;
  for (const auto& e : s.events) {
    EXPECT_GT(e["seq"].get<std::int64_t>(), last_seq);
    last_seq = e["seq"];
  }
  // Each frame message has its binary JPEG (same id), decodable at the camera's size, and the
  // detections name the frame they belong to.
  const auto frames = of_type(s, "frame");
  ASSERT_EQ(frames.size(), 3u);
  ASSERT_EQ(s.jpegs.size(), 3u);
  std::set<std::uint64_t> frame_ids;
  for (const auto& f : frames) {
    const auto id = f["frame_id"].get<std::uint64_t>();
    frame_ids.insert(id);
    ASSERT_TRUE(s.jpegs.count(id)) << f.dump();
    const auto& h = s.headers.at(id);
    EXPECT_EQ(h.trial_id, trial);
    EXPECT_EQ(h.view, f["view"].get<int>());
    EXPECT_NEAR(h.head_yaw_deg, f["head_yaw_deg"].get<double>(), 1e-3);
    const auto& bytes = s.jpegs.at(id);
    EXPECT_EQ(bytes.size(), f["bytes"].get<std::size_t>());
    cv::Mat img = cv::imdecode(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, f["width"].get<int>());
    EXPECT_EQ(img.rows, f["height"].get<int>());
  }
  for (const auto& d : of_type(s, "detections")) EXPECT_TRUE(frame_ids.count(d["frame_id"].get<std::uint64_t>()));
}

std::string run_scenario(HttpClient& c, const std::string& token, int seed) {
  auto r = c.post_json(std::string("/api/scenarios/") + kScenario + "/run", {{"seed", seed}}, token);
  if (r.status != 202) throw std::runtime_error("run: HTTP " + std::to_string(r.status) + " " + r.body);
  return r.json()["trial_id"];
}

TEST(RealTrial, ScenarioStreamsEveryEventAndTheStoredTrialMatches) {
  REQUIRE_FEAR_MODULE();
  const auto site = make_site("real-run");
  ServerProcess p(site.dir, serve_args(site));
  HttpClient c(p.host(), p.port());
  const std::string token = read_token(site);
  auto ws = subscribe(p);
  auto health = c.get("/api/health").json();
  EXPECT_EQ(health["controller"], true);
  auto state = c.get("/api/state").json();
  EXPECT_EQ(state["controller"]["robot"], "sim");
  EXPECT_FALSE(state["fear_classes"].empty());

  // Control needs the token; without a trial running they succeed.
  EXPECT_EQ(c.request(verb::post, "/api/control/arm").status, 401);
  auto arm = c.request(verb::post, "/api/control/arm", "", "", HttpClient::auth(token));
  ASSERT_EQ(arm.status, 200) << arm.body;
  EXPECT_EQ(arm.json()["state"]["armed"], true);
  EXPECT_EQ(c.request(verb::post, "/api/control/disarm", "", "", HttpClient::auth(token)).json()["state"]["armed"], false);
  const std::string fixed = state["fear_classes"][0];
  auto mode = c.put_json("/api/control/fear_class", {{"mode", "fixed"}, {"class", fixed}}, token);
  ASSERT_EQ(mode.status, 200) << mode.body;
  EXPECT_EQ(mode.json()["state"]["fixed_class"], fixed);
  EXPECT_EQ(c.put_json("/api/control/sensitivity", {{"value", 0.6}}, token).json()["state"]["sensitivity"], 0.6);

  const std::string trial = run_scenario(c, token, 3);
  // While it runs, a second run or trigger is refused as busy.
  EXPECT_EQ(c.post_json(std::string("/api/scenarios/") + kScenario + "/run", json::object(), token).status, 409);
  const auto sound = read_file(json::parse(std::ifstream(source_dir() / "config/scenarios/dog_bark.json"))["sound"]["file"].get<std::string>());
  MultipartBuilder busy;
  busy.file("sound", "dog.wav", "audio/wav", sound).field("azimuth_deg", "10");
  auto [busy_body, busy_type] = busy.finish();
  EXPECT_EQ(c.request(verb::post, "/api/trigger", busy_body, busy_type, HttpClient::auth(token)).status, 409);

  const auto s = collect(*ws, trial);
  expect_complete_stream(s, trial);
  EXPECT_EQ(of_type(s, "trial_started").at(0)["scenario"], kScenario);
  EXPECT_EQ(of_type(s, "trial_started").at(0)["seed"], 3);
  EXPECT_EQ(of_type(s, "motion_planned").at(0)["fear_class"], fixed);
  EXPECT_NEAR(of_type(s, "loud_sound").at(0)["true_azimuth_deg"].get<double>(), 35.0, 1e-9);
  expect_stored_as_streamed(c, trial, s);
  auto listed = c.get(std::string("/api/trials?scenario=") + kScenario).json();
  EXPECT_EQ(listed["total"], 1);

  // A trigger from an uploaded sound and azimuth, in the scenario's scene.
  MultipartBuilder mp;
  mp.file("sound", "dog.wav", "audio/wav", sound).field("azimuth_deg", "-40").field("scenario", kScenario).field("seed", "5");
  auto [body, type] = mp.finish();
  auto tr = c.request(verb::post, "/api/trigger", body, type, HttpClient::auth(token));
  ASSERT_EQ(tr.status, 202) << tr.body;
  const std::string triggered = tr.json()["trial_id"];
  EXPECT_NE(triggered, trial);
  const auto t = collect(*ws, triggered);
  expect_complete_stream(t, triggered);
  // The captured clip is stored with the trial: the uploaded bark as the robot heard it.
  auto clip = c.get("/api/trials/" + triggered + "/media/clip.wav");
  ASSERT_EQ(clip.status, 200);
  const auto heard = audio::decode_audio(clip.body);
  EXPECT_NEAR(heard.duration_s(), of_type(t, "sound_classes").at(0)["clip_duration_s"].get<double>(), 0.01);
  EXPECT_EQ(of_type(t, "trial_started").at(0)["source"], "trigger");
  EXPECT_NEAR(of_type(t, "loud_sound").at(0)["true_azimuth_deg"].get<double>(), -40.0, 1e-9);
  EXPECT_NEAR(of_type(t, "loud_sound").at(0)["azimuth_deg"].get<double>(), -40.0, 20.0);  // localised
  expect_stored_as_streamed(c, triggered, t);

  // Bad uploads are refused with 400 and leave the module idle.
  MultipartBuilder bad;
  bad.file("sound", "x.wav", "audio/wav", "RIFF not really a wav file").field("azimuth_deg", "10");
  auto [bad_body, bad_type] = bad.finish();
  auto refused = c.request(verb::post, "/api/trigger", bad_body, bad_type, HttpClient::auth(token));
  EXPECT_EQ(refused.status, 400) << refused.body;
  EXPECT_TRUE(refused.is_json_error());
  EXPECT_TRUE(c.get("/api/state").json()["controller"]["trial"].is_null());

  // Graceful shutdown in the middle of a trial: the trial is aborted and stored as such.
  const std::string last = run_scenario(c, token, 4);
  ASSERT_TRUE(ws->read_type("trial_started", 60s));
  EXPECT_EQ(p.kill(SIGTERM), 0);
  store::Store st(site.data);
  const auto rec = st.trial(last);
  ASSERT_TRUE(rec);
  EXPECT_EQ((*rec)["status"], "aborted");
  EXPECT_EQ((*rec)["abort_reason"], "shutdown");
  EXPECT_EQ((*rec)["events"].back()["type"], "state");
  EXPECT_EQ((*rec)["events"].back()["data"]["state"], "aborted");
}

TEST(RealTrial, KillDashNineMidTrialKeepsEveryCompletedTrial) {
  REQUIRE_FEAR_MODULE();
  const auto site = make_site("real-kill9");
  std::vector<std::string> done;
  std::map<std::string, json> records;
  std::map<std::string, std::string> view0;
  std::string aborted;
  {
    ServerProcess p(site.dir, serve_args(site));
    HttpClient c(p.host(), p.port());
    const std::string token = read_token(site);
    auto ws = subscribe(p);
    for (int i = 0; i < 2; ++i) {
      const auto id = run_scenario(c, token, 10 + i);
      const auto s = collect(*ws, id);
      ASSERT_EQ(s.end, "trial_done") << "trial " << i << ": "
                                     << (of_type(s, "trial_aborted").empty() ? std::string("no end") : of_type(s, "trial_aborted").at(0).dump());
      done.push_back(id);
      records[id] = c.get("/api/trials/" + id).json();
      view0[id] = c.get("/api/trials/" + id + "/media/view0.jpg").body;
    }
    // A third trial, killed once it is under way (its first frame was streamed).
    aborted = run_scenario(c, token, 12);
    bool mid_trial = false;
    for (int i = 0; i < 2000 && !mid_trial; ++i) {
      auto m = ws->read(60s);
      ASSERT_TRUE(m) << "the third trial never got going";
      mid_trial = m->binary && server::decode_frame(m->data).header.trial_id == aborted;  // not a live frame
    }
    EXPECT_EQ(p.kill(SIGKILL), 128 + SIGKILL);
  }
  ServerProcess p(site.dir, serve_args(site));
  HttpClient c(p.host(), p.port());
  const std::string token = read_token(site);
  for (const auto& id : done) {
    auto r = c.get("/api/trials/" + id);
    ASSERT_EQ(r.status, 200) << id;
    const auto rec = r.json();
    EXPECT_EQ(rec["status"], "done");
    EXPECT_EQ(rec["events"], records[id]["events"]);
    EXPECT_EQ(rec["timings_ms"], records[id]["timings_ms"]);
    EXPECT_EQ(rec["media"].size(), records[id]["media"].size());
    EXPECT_EQ(c.get("/api/trials/" + id + "/media/view0.jpg").body, view0[id]);
    auto wav = c.get("/api/trials/" + id + "/media/speech.wav");
    ASSERT_EQ(wav.status, 200);
    EXPECT_GT(audio::decode_audio(wav.body).frames(), 0u);
  }
  auto third = c.get("/api/trials/" + aborted);
  ASSERT_EQ(third.status, 200);
  EXPECT_NE(third.json()["status"], "done");
  EXPECT_EQ(c.get("/api/trials?status=done").json()["total"], 2);
  // The restarted server works: control answers, and the store takes new records.
  EXPECT_EQ(c.request(verb::post, "/api/control/arm", "", "", HttpClient::auth(token)).status, 200);
  EXPECT_EQ(c.post_json("/api/sessions", {{"participant", "after-crash"}}, token).status, 201);
  EXPECT_EQ(p.kill(SIGTERM), 0);
}

}  // namespace
}  // namespace startle::test
