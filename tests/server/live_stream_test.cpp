// Live streams from the real server on SimRobot, idle (no trial): a /ws client subscribed to
// frames and audio_level gets the robot's current camera view (binary STFR frames, view -1,
// decodable JPEGs at the camera's size) at ≥ 10 frames/s and the microphone levels (RMS and
// peak dBFS per channel) at ≥ 5 messages/s; a client that subscribes to neither gets none, and
// per-client rate caps still apply.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "server/ws/frame_header.hpp"
#include "tests/server/real_site.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;

struct Counts {
  int frames = 0, levels = 0, other = 0;
  double seconds = 0;
  json last_level;
  std::string last_jpeg;
};

Counts count_for(WsClient& ws, std::chrono::milliseconds span) {
  Counts c;
  const auto t0 = std::chrono::steady_clock::now();
  const auto end = t0 + span;
  while (std::chrono::steady_clock::now() < end) {
    auto m = ws.read(std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()));
    if (!m) break;
    if (m->binary) {
      const auto d = server::decode_frame(m->data);
      if (d.header.view == -1 && d.header.trial_id.empty()) {
        ++c.frames;
        c.last_jpeg = std::string(d.jpeg);
      }
      continue;
    }
    const auto j = m->json();
    if (j["type"] == "audio_level") {
      ++c.levels;
      c.last_level = j;
    } else if (j["type"] != "frame") {
      ++c.other;
    }
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

TEST(LiveStream, AnIdleServerStreamsLiveFramesAndLevels) {
  STARTLE_REQUIRE_FEAR_MODULE();
  RealSite site("live-stream");
  ServerProcess p(site.dir, site.args());

  WsClient ws(p.host(), p.port());
  ws.send_json({{"type", "subscribe"}, {"topics", {"frames", "audio_level"}}});
  ASSERT_TRUE(ws.read_type("subscribed"));
  WsClient quiet(p.host(), p.port());  // subscribes to state only
  quiet.send_json({{"type", "subscribe"}, {"topics", {"state"}}});
  ASSERT_TRUE(quiet.read_type("subscribed"));

  count_for(ws, 1000ms);  // the feed starts within its first period
  const auto c = count_for(ws, 4000ms);
  const double fps = c.frames / c.seconds, lps = c.levels / c.seconds;
  std::cout << "live: " << fps << " frames/s, " << lps << " levels/s over " << c.seconds << " s\n";
  EXPECT_GE(fps, 10.0);
  EXPECT_GE(lps, 5.0);
  EXPECT_LE(lps, 12.0) << "10 Hz of audio, not more";

  ASSERT_FALSE(c.last_jpeg.empty());
  const cv::Mat img = cv::imdecode(std::vector<std::uint8_t>(c.last_jpeg.begin(), c.last_jpeg.end()), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
  const auto& l = c.last_level;
  ASSERT_EQ(l["rms_dbfs"].size(), 4u) << l.dump();
  ASSERT_EQ(l["peak_dbfs"].size(), 4u);
  for (std::size_t ch = 0; ch < 4; ++ch) {
    // The simulated room's self-noise (sim.noise_dbfs = -65 dBFS RMS) on every microphone.
    EXPECT_NEAR(l["rms_dbfs"][ch].get<double>(), -65.0, 3.0) << l.dump();
    EXPECT_GT(l["peak_dbfs"][ch].get<double>(), l["rms_dbfs"][ch].get<double>());
  }
  EXPECT_TRUE(l["trial"].is_null());

  // The quiet client got none of it.
  const auto q = count_for(quiet, 500ms);
  EXPECT_EQ(q.frames, 0);
  EXPECT_EQ(q.levels, 0);

  // A rate cap per client still holds for live frames.
  ws.send_json({{"type", "set_rate"}, {"topic", "frames"}, {"max_hz", 4}});
  count_for(ws, 500ms);
  const auto capped = count_for(ws, 3000ms);
  EXPECT_LE(capped.frames / capped.seconds, 5.0);
  EXPECT_GE(capped.frames, 6);
  EXPECT_EQ(p.kill(SIGTERM), 0);
}

}  // namespace
}  // namespace startle::test
