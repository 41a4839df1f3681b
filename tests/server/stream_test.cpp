// /ws against an in-process server: a scenario run over REST streams its whole event sequence
// with binary JPEG frames, the trial is stored before trial_done arrives; queues, drops, rate
// caps, slow-client disconnects, ping latency, origin and token checks.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "server/ws/frame_header.hpp"
#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {
// A state event whose state string marks it (and `pad` makes it as large as needed).
pipeline::TrialEvent state_event(const std::string& marker, const std::string& pad = "") {
  return pipeline::make_event("", 0.0, pipeline::payload::State{marker, false, pad});
}
}  // namespace

namespace {
using nlohmann::json;
using namespace std::chrono_literals;

TEST(Stream, RunScenarioStreamsEveryEventAndStoresTheTrial) {
  ServerFixture f("stream-run");
  auto ws = f.ws();
  ws->send_json({{"type", "subscribe"}, {"topics", {"trial", "frames"}}});
  ASSERT_TRUE(ws->read_type("subscribed"));

  auto run = f.http->post_json("/api/scenarios/dog_left/run", {{"seed", 7}}, f.token());
  ASSERT_EQ(run.status, 202) << run.body;
  const std::string trial = run.json()["trial_id"];

  std::vector<std::string> types;
  std::vector<std::uint64_t> binary_ids, detection_frame_ids;
  std::int64_t last_seq = 0;
  int decoded_views = 0;
  for (int i = 0; i < 200; ++i) {
    auto m = ws->read(20s);
    ASSERT_TRUE(m) << "stream ended before trial_done";
    if (m->binary) {
      auto d = server::decode_frame(m->data);
      EXPECT_EQ(d.header.trial_id, trial);
      std::vector<std::uint8_t> bytes(d.jpeg.begin(), d.jpeg.end());
      cv::Mat img = cv::imdecode(bytes, cv::IMREAD_COLOR);
      ASSERT_FALSE(img.empty());
      EXPECT_EQ(img.cols, 64);
      EXPECT_EQ(img.rows, 48);
      EXPECT_EQ(d.header.view, decoded_views);
      EXPECT_NEAR(d.header.head_yaw_deg, 60.0 + 15.0 * (decoded_views - 1), 1e-4);
      binary_ids.push_back(d.header.frame_id);
      ++decoded_views;
      continue;
    }
    auto j = m->json();
    if (j["trial"] != trial) continue;  // state messages carry no trial
    EXPECT_GT(j["seq"].get<std::int64_t>(), last_seq);
    last_seq = j["seq"];
    types.push_back(j["type"]);
    if (j["type"] == "detections") detection_frame_ids.push_back(j["frame_id"]);
    if (j["type"] == "trial_done") {
      // Committed before it was published: the REST record is already complete.
      auto t = f.http->get("/api/trials/" + trial);
      ASSERT_EQ(t.status, 200);
      auto rec = t.json();
      EXPECT_EQ(rec["status"], "done");
      EXPECT_EQ(rec["verdict"], "dog");
      EXPECT_EQ(rec["scenario"], "dog_left");
      EXPECT_EQ(rec["media"].size(), 3u);
      EXPECT_EQ(rec["timings_ms"]["onset_to_first_command_ms"], 7.5);
      EXPECT_EQ(rec["scores"]["pairs"][0]["object"], "dog");
      break;
    }
  }
  const std::vector<std::string> expected = {"trial_started", "loud_sound", "motion_planned", "frame", "detections",
                                             "frame", "detections", "frame", "detections", "sound_classes", "scores",
                                             "verdict", "speech", "timings", "trial_done"};
  EXPECT_EQ(types, expected);
  EXPECT_EQ(decoded_views, 3);
  EXPECT_EQ(binary_ids, detection_frame_ids);  // boxes name the frame they belong to

  // The stored views are the streamed JPEGs, served with ETag and byte ranges.
  auto img = f.http->get("/api/trials/" + trial + "/media/view1.jpg");
  ASSERT_EQ(img.status, 200);
  EXPECT_EQ(img.header("content-type"), "image/jpeg");
  EXPECT_FALSE(cv::imdecode(std::vector<std::uint8_t>(img.body.begin(), img.body.end()), cv::IMREAD_COLOR).empty());
  auto part = f.http->get("/api/trials/" + trial + "/media/view1.jpg", {{"Range", "bytes=2-9"}});
  EXPECT_EQ(part.status, 206);
  EXPECT_EQ(part.body, img.body.substr(2, 8));
  EXPECT_EQ(part.header("content-range"), "bytes 2-9/" + std::to_string(img.body.size()));
  EXPECT_EQ(f.http->get("/api/trials/" + trial + "/media/view1.jpg", {{"If-None-Match", img.header("etag")}}).status, 304);
  auto list = f.http->get("/api/trials?scenario=dog_left").json();
  EXPECT_EQ(list["total"], 1);
}

TEST(Stream, TriggerFromAnUploadedSound) {
  ServerFixture f("stream-trigger");
  auto ws = f.ws();
  MultipartBuilder mp;
  mp.file("sound", "bang.wav", "audio/wav", std::string("RIFF") + std::string(100, '\0')).field("azimuth_deg", "-30.5");
  auto [body, type] = mp.finish();
  auto r = f.http->request(beast::http::verb::post, "/api/trigger", body, type, HttpClient::auth(f.token()));
  ASSERT_EQ(r.status, 202) << r.body;
  auto loud = ws->read_type("loud_sound", 20s);
  ASSERT_TRUE(loud);
  EXPECT_DOUBLE_EQ((*loud)["azimuth_deg"].get<double>(), -30.5);
  EXPECT_EQ(f.controller->last_trigger_bytes(), 104u);
  auto done = ws->read_type("trial_done", 20s);
  ASSERT_TRUE(done);
  EXPECT_EQ((*done)["verdict"], "not in view");
}

TEST(Stream, ControlMessagesNeedTheToken) {
  ServerFixture f("stream-control");
  auto ws = f.ws();
  ws->send_json({{"type", "control"}, {"action", "arm"}, {"id", 1}});
  auto e = ws->read_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ((*e)["detail"]["status"], 401);
  EXPECT_EQ((*e)["id"], 1);
  ws->send_json({{"type", "auth"}, {"token", "wrong-token-value"}});
  ASSERT_TRUE(ws->read_type("error"));
  ws->send_json({{"type", "auth"}, {"token", f.token()}});
  auto ok = ws->read_type("auth");
  ASSERT_TRUE(ok);
  ws->send_json({{"type", "control"}, {"action", "arm"}});
  auto res = ws->read_type("control_result");
  ASSERT_TRUE(res);
  EXPECT_EQ((*res)["result"]["state"]["armed"], true);
  ws->send_json({{"type", "control"}, {"action", "sensitivity"}, {"value", 3}});
  EXPECT_TRUE(ws->read_type("error"));
  ws->send_json({{"type", "control"}, {"action", "run"}, {"scenario", "window_right"}});
  auto run = ws->read_type("control_result");
  ASSERT_TRUE(run);
  EXPECT_EQ((*run)["result"]["trial_id"].get<std::string>().rfind("t-test-", 0), 0u);
  EXPECT_TRUE(ws->read_type("trial_done", 20s));
  // A token given at the handshake authorises control at once.
  auto ws2 = f.ws(HttpClient::auth(f.token()));
  ws2->send_json({{"type", "control"}, {"action", "disarm"}});
  auto res2 = ws2->read_type("control_result");
  ASSERT_TRUE(res2);
  EXPECT_EQ((*res2)["result"]["state"]["armed"], false);
}

TEST(Stream, BadClientMessagesGetErrorsAndTheConnectionSurvives) {
  ServerFixture f("stream-bad");
  auto ws = f.ws();
  for (const json& bad : {json{{"type", "subscribe"}, {"topics", {"nope"}}}, json{{"type", "subscribe"}, {"topics", "trial"}},
                          json{{"type", "set_rate"}, {"topic", "trial"}, {"max_hz", 1}},
                          json{{"type", "set_rate"}, {"topic", "frames"}, {"max_hz", -1}},
                          json{{"type", "set_rate"}, {"topic", "frames"}}, json{{"type", "fly"}}, json{{"no_type", 1}}}) {
    ws->send_json(bad);
    auto e = ws->read_type("error");
    ASSERT_TRUE(e) << bad.dump();
    EXPECT_TRUE((*e)["error"].is_string());
  }
  ws->send_json({{"type", "ping"}, {"t", 12.5}});
  auto pong = ws->read_type("pong");
  ASSERT_TRUE(pong);
  EXPECT_EQ((*pong)["t"], 12.5);
}

TEST(Stream, OriginAndTokenAreCheckedAtTheHandshake) {
  ServerFixture f("stream-origin", {{"allowed_origins", {"http://dashboard.example"}}});
  const auto port = f.app->port();
  const std::string self = "127.0.0.1:" + std::to_string(port);
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", port, "/ws", {{"Origin", "http://evil.example"}}), 403);
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", port, "/ws", {{"Origin", "http://" + self}, {"Host", self}}), 101);
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", port, "/ws", {{"Origin", "http://dashboard.example"}}), 101);
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", port, "/ws", HttpClient::auth("not-the-token")), 401);
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", port, "/elsewhere", {}), 404);
}

TEST(Stream, PrivateReadStreamsNothingBeforeAValidAuthMessage) {
  ServerFixture f("stream-private", {{"public_read", false}});
  // Browsers cannot send headers on a WebSocket: the handshake is accepted, but nothing is
  // streamed and nothing but auth/ping is answered until the first valid auth message.
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", f.app->port(), "/ws", {}), 101);
  EXPECT_EQ(ws_upgrade_status("127.0.0.1", f.app->port(), "/ws", HttpClient::auth(f.token())), 101);
  auto ws = f.ws();
  ws->send_json({{"type", "subscribe"}, {"topics", {"state"}}});
  auto refused = ws->read_type("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["detail"]["status"], 401);
  f.bus.publish(state_event("idle"));
  f.bus.flush();
  ws->send_json({{"type", "auth"}, {"token", "wrong-token"}});
  ASSERT_TRUE(ws->read_type("error"));
  ws->send_json({{"type", "auth"}, {"token", f.token()}});
  auto next = ws->read(std::chrono::seconds(10));
  ASSERT_TRUE(next);
  EXPECT_EQ(next->json().value("type", ""), "auth") << "the state event published before auth reached the client";
  f.bus.publish(state_event("idle"));
  f.bus.flush();
  EXPECT_TRUE(ws->read_type("state"));
  // The token is never taken from a URL.
  EXPECT_EQ(f.http->get("/api/trials").status, 401);
  EXPECT_EQ(f.http->get("/api/trials?token=" + f.token()).status, 401);
  EXPECT_EQ(f.http->get("/api/trials", {{"X-Startle-Token", f.token()}}).status, 401);
  EXPECT_EQ(f.http->get("/api/trials", HttpClient::auth(f.token())).status, 200);
  EXPECT_EQ(f.http->get("/api/health").status, 200);
}

pipeline::TrialEvent live_frame(std::shared_ptr<const std::vector<std::uint8_t>> jpeg) {
  pipeline::payload::Frame frame;
  frame.live = true;
  auto e = pipeline::make_event("", 0.0, frame);
  e.jpeg = std::move(jpeg);
  return e;
}

TEST(Stream, StaleFramesAreDroppedButEventsNeverAre) {
  ServerFixture f("stream-drop");
  // The small window means the kernel holds only the server's send buffer (at most a few MB)
  // while the client is not reading.
  auto ws = f.ws_with_small_window();
  ws->send_json({{"type", "subscribe"}, {"topics", {"frames", "state"}}});
  ASSERT_TRUE(ws->read_type("subscribed"));
  // 300 frames of 100 KB (30 MB): far more than the socket buffers hold. Each publish is
  // flushed so that every frame reaches the session's queue; otherwise a busy machine lets the
  // bus coalesce them first, the few that get through fit in the buffers and the session
  // never has to drop one.
  auto big = std::make_shared<const std::vector<std::uint8_t>>(100 * 1024, std::uint8_t{0x42});
  constexpr int kFrames = 300, kEvents = 30;
  for (int i = 0; i < kFrames; ++i) {
    f.bus.publish(live_frame(big));
    if (i % (kFrames / kEvents) == 0) f.bus.publish(state_event("n:" + std::to_string(i / (kFrames / kEvents))));
    f.bus.flush();
  }
  std::this_thread::sleep_for(300ms);  // the client is not reading meanwhile
  int frames = 0, events = 0;
  std::uint64_t last_frame = 0;
  while (events < kEvents || frames == 0) {
    auto m = ws->read(20s);
    ASSERT_TRUE(m) << "stream ended: " << events << " events, " << frames << " frames";
    if (m->binary) {
      auto d = server::decode_frame(m->data);
      EXPECT_GT(d.header.frame_id, last_frame);
      last_frame = d.header.frame_id;
      ++frames;
    } else if (auto j = m->json(); j["type"] == "state" && j["state"].get<std::string>().rfind("n:", 0) == 0) {
      EXPECT_EQ(j["state"], "n:" + std::to_string(events));  // every event, in order
      ++events;
    }
  }
  EXPECT_EQ(events, kEvents);
  EXPECT_LT(frames, kFrames);
  auto stats = f.http->get("/api/clients").json();
  ASSERT_EQ(stats["clients"].size(), 1u);
  EXPECT_GT(stats["clients"][0]["dropped_stale"].get<int>(), 0) << stats.dump();
}

TEST(Stream, ClientRateCapAppliesToLiveFrames) {
  ServerFixture f("stream-rate");
  auto ws = f.ws();
  ws->send_json({{"type", "subscribe"}, {"topics", {"frames"}}});
  ws->send_json({{"type", "set_rate"}, {"topic", "frames"}, {"max_hz", 0.5}});
  ASSERT_TRUE(ws->read_type("rate"));
  auto small = make_jpeg(32, 24, 1);
  for (int i = 0; i < 40; ++i) f.bus.publish(live_frame(small));
  f.bus.publish(state_event("end"));
  int frames = 0;
  for (;;) {
    auto m = ws->read(20s);
    ASSERT_TRUE(m);
    if (m->binary) ++frames;
    else if (m->json().value("state", "") == "end") break;
  }
  EXPECT_GE(frames, 1);
  EXPECT_LE(frames, 2);  // 40 frames published within far less than the 2 s interval
  auto stats = f.http->get("/api/clients").json();
  // The bus may already coalesce some frames; every one that reached the client's queue and
  // was not sent was refused by the cap.
  EXPECT_GE(stats["clients"][0]["dropped_rate"].get<int>(), 1);
}

// A client that stops reading while frames stream: its stale frames are dropped first, then,
// with events stuck behind a write that makes no progress, it is disconnected with a reason.
// A client reading alongside gets every event in order and its frames. Its small SO_RCVBUF keeps
// the stalled client's TCP window tiny, so the server's writes to it block after a few MB.
TEST(Stream, AClientThatStopsReadingLosesFramesThenIsDisconnectedOthersKeepTheirRate) {
  ServerFixture f("stream-slow", {{"ws", {{"max_queued_frames", 32}, {"max_queued_events", 5000},
                                          {"max_queued_event_bytes", 64 << 20}, {"event_write_timeout_ms", 1000},
                                          {"ping_interval_ms", 100}}}});
  auto stalled = f.ws_with_small_window();
  auto good = f.ws();
  for (auto* c : {stalled.get(), good.get()}) {
    c->send_json({{"type", "subscribe"}, {"topics", {"frames", "state"}}});
    ASSERT_TRUE(c->read_type("subscribed"));
  }
  // From here on `stalled` never reads; `good` reads everything on its own thread.
  constexpr int kRounds = 200;
  std::atomic<bool> stop{false};
  std::atomic<int> events{0}, frames{0};
  std::atomic<bool> in_order{true};
  std::thread reader([&] {
    while (!stop && (events < kRounds || frames < kRounds)) {
      auto m = good->read(200ms);
      if (!m) {
        if (good->closed()) break;
        continue;
      }
      if (m->binary) {
        ++frames;
        continue;
      }
      auto j = m->json();
      const std::string marker = j.value("state", "");
      if (marker.rfind("k:", 0) != 0) continue;
      if (marker != "k:" + std::to_string(events.load())) in_order = false;
      ++events;
    }
  });
  // 200 rounds of a 50 KB frame and a 40 KB event (18 MB): far more than the stalled client's
  // socket buffers take. Paced (about 6 MB/s) so that a reading client, even under ASan on a
  // loaded CI machine, is never more than a few frames behind.
  auto frame = std::make_shared<const std::vector<std::uint8_t>>(50 * 1024, std::uint8_t{0x42});
  const std::string pad(40000, 'p');
  for (int k = 0; k < kRounds; ++k) {
    f.bus.publish(live_frame(frame));
    f.bus.publish(state_event("k:" + std::to_string(k), pad));
    std::this_thread::sleep_for(15ms);
  }
  f.bus.flush();
  json gone;
  for (int i = 0; i < 400 && gone.is_null(); ++i) {
    const json hub_stats = f.app->hub().stats();  // a named copy: the loop must not range over a temporary's member
    for (const auto& d : hub_stats["recent_disconnects"])
      if (d["reason"].get<std::string>().find("too slow for events") != std::string::npos) gone = d;
    if (gone.is_null()) std::this_thread::sleep_for(50ms);
  }
  for (int i = 0; i < 400 && (events < kRounds || frames < kRounds * 95 / 100); ++i) std::this_thread::sleep_for(50ms);
  stop = true;
  reader.join();
  ASSERT_FALSE(gone.is_null()) << f.app->hub().stats().dump();
  EXPECT_GT(gone["dropped_stale"].get<int>(), 0);  // frames went first
  EXPECT_LT(gone["sent_messages"].get<int>(), 2 * kRounds);
  EXPECT_EQ(events.load(), kRounds);
  EXPECT_TRUE(in_order);
  EXPECT_GE(frames.load(), kRounds * 95 / 100) << f.app->hub().stats().dump();
  EXPECT_FALSE(good->closed());
  auto stats = f.http->get("/api/clients").json();
  ASSERT_EQ(stats["clients"].size(), 1u);  // only the reading client is left
}

TEST(Stream, PingRoundTripIsMeasured) {
  ServerFixture f("stream-ping");
  auto ws = f.ws();
  json stats;
  for (int i = 0; i < 100; ++i) {
    ws->read(50ms);  // reading lets the client answer the server's pings
    ws->send_json({{"type", "stats"}});
    auto s = ws->read_type("stats");
    ASSERT_TRUE(s);
    stats = *s;
    if (!stats["rtt_ms"].is_null()) break;
  }
  ASSERT_FALSE(stats["rtt_ms"].is_null());
  EXPECT_GE(stats["rtt_ms"].get<double>(), 0.0);
}

TEST(Stream, GracefulStopAbortsTheRunningTrialAndStoresIt) {
  std::string trial;
  std::filesystem::path data;
  {
    ServerFixture f("stream-stop", {}, true, std::chrono::milliseconds(2000));
    auto run = f.http->post_json("/api/scenarios/dog_left/run", json::object(), f.token());
    ASSERT_EQ(run.status, 202);
    trial = run.json()["trial_id"];
    EXPECT_EQ(f.http->post_json("/api/scenarios/dog_left/run", json::object(), f.token()).status, 409);
    data = f.dir / "data";
    f.app->stop();
  }
  store::Store s(data);
  auto t = s.trial(trial);
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)["status"], "aborted");
  EXPECT_EQ((*t)["abort_reason"], "server shutting down");
}

}  // namespace
}  // namespace startle::test
