// The live camera on SimRobot: while wanted, frames outside any trial (view -1) with the
// current head yaw arrive at the configured rate as decodable JPEGs of the rendered view;
// while nobody wants them, none are made. Droppable on the bus, unlike a trial's views.
#include "core/pipeline/live_camera.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/robot/sim_robot.hpp"

namespace startle::pipeline {
namespace {
using namespace std::chrono_literals;

std::shared_ptr<robot::SimRobot> sim() {
  robot::SimRobotParams p;
  robot::SceneCameraSpec spec;
  spec.camera.width = 160;
  spec.camera.height = 120;
  return std::make_shared<robot::SimRobot>(p, spec, [](const std::vector<float>& mono, int sr, const robot::SoundPlacement&) {
    audio::AudioClip c;
    c.sample_rate = sr;
    c.channels.assign(4, mono);
    return c;
  });
}

TEST(LiveCamera, PublishesTheCurrentViewAtItsRateWhileWanted) {
  auto robot = sim();
  EventBus bus;
  std::mutex m;
  std::vector<TrialEvent> frames;
  auto sub = bus.subscribe([&](const TrialEvent& e) {
    std::lock_guard lock(m);
    if (e.type == event::kFrame) frames.push_back(e);
  }, 1000);
  std::atomic<bool> wanted{false};
  robot->turn({0.5, 0.0, 0.0});
  LiveCamera live(robot, bus, 20, [&] { return wanted.load(); });
  std::this_thread::sleep_for(300ms);
  bus.flush();
  EXPECT_TRUE(frames.empty()) << "nothing while nobody watches";
  EXPECT_EQ(live.published(), 0u);

  wanted = true;
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(1500ms);
  wanted = false;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::this_thread::sleep_for(200ms);
  bus.flush();
  std::lock_guard lock(m);
  const double rate = static_cast<double>(frames.size()) / secs;
  EXPECT_GE(rate, 12.0) << frames.size() << " frames in " << secs << " s";
  EXPECT_LE(rate, 22.0);
  ASSERT_FALSE(frames.empty());
  const auto& f = frames.back();
  EXPECT_TRUE(f.trial_id.empty());
  EXPECT_TRUE(f.droppable());
  const auto* frame = f.as<payload::Frame>();
  ASSERT_TRUE(frame);
  EXPECT_TRUE(frame->live);
  EXPECT_EQ(frame->view, -1);
  EXPECT_EQ(frame->width, 160);
  ASSERT_TRUE(f.jpeg);
  const cv::Mat img = cv::imdecode(*f.jpeg, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 160);
  EXPECT_EQ(img.rows, 120);
  // The view follows the head: once the turn has finished, the frames carry its yaw.
  EXPECT_NEAR(frame->head_yaw_deg, 0.5 * 180 / M_PI, 0.01);
  live.stop();
  EXPECT_GE(live.published(), frames.size());
}

TEST(LiveCamera, RefusesBadRates) {
  EventBus bus;
  EXPECT_THROW(LiveCamera(sim(), bus, 0, {}), std::invalid_argument);
  EXPECT_THROW(LiveCamera(sim(), bus, 1000, {}), std::invalid_argument);
  EXPECT_THROW(LiveCamera(nullptr, bus, 10, {}), std::invalid_argument);
}

}  // namespace
}  // namespace startle::pipeline
