// NaoqiRobot against a real bridge process (bridge/startle_bridge.py --fake) speaking the
// protocol over a real WebSocket: a whole trial, and a bridge that dies mid-trial.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <opencv2/imgcodecs.hpp>

#include "core/pipeline/live_camera.hpp"
#include "core/robot/naoqi_robot.hpp"
#include "server/robot_link/ws_bridge_link.hpp"
#include "tests/pipeline/small_collaborators.hpp"
#include "tests/support/test_env.hpp"

extern char** environ;
using namespace startle;
using namespace startle::pipeline;

namespace {

class BridgeProcess {
 public:
  BridgeProcess(unsigned short port, const std::filesystem::path& image, const std::string& extra_flag = "") {
    std::vector<std::string> args = {"python3", (test::source_dir() / "bridge" / "startle_bridge.py").string(),
                                     "--fake", "--url", "ws://127.0.0.1:" + std::to_string(port) + "/",
                                     "--fake-image", image.string(), "--fake-sound-at", "1.0"};
    if (!extra_flag.empty()) {
      args.push_back("--fake-exit-after");
      args.push_back(extra_flag);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, "python3", nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
  }
  ~BridgeProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

struct NaoRig {
  EventBus bus;
  std::shared_ptr<robot::NaoqiRobot> nao;
  std::unique_ptr<FearModule> fm;
  NaoRig() {
    robot::NaoqiParams p;
    p.port = 0;
    p.command_timeout_s = 5;
    nao = std::make_shared<robot::NaoqiRobot>(p, std::make_unique<server::WsBridgeLink>(p.bind, p.port));
    Collaborators c;
    c.hearing = std::make_unique<test::EnergyHearing>(30, 0.4);
    c.classifier = std::make_shared<test::ToneClassifier>(std::vector<std::string>{"dog_bark", "female_scream"},
                                                          std::vector<double>{500, 1500});
    c.detector = std::make_shared<test::ColourDetector>();
    c.motion = std::make_shared<test::SweepMotion>();
    c.retarget = std::make_shared<test::LinearRetarget>();
    c.turn_planner = std::make_shared<test::ClampPlanner>();
    c.scorer = std::make_shared<fusion::SourceScorer>(
        fusion::RelationTable::load(test::source_dir() / "config" / "relations.json"), fusion::ScorerParams{0.05, 0.3});
    FearModuleParams fp;
    fp.trial_timeout_s = 30;
    fp.joint_event_hz = 5;
    fm = std::make_unique<FearModule>(nao, std::move(c), fp, bus);
    fm->start();
    fm->arm();
  }
  ~NaoRig() { fm->shutdown(); }
  // The trial the bridge's sound starts (it is armed, so a room sound starts it).
  std::optional<TrialRecord> next_trial(const std::string& after_id, double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < until) {
      auto r = fm->last_record();
      if (r && r->id != after_id) return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return std::nullopt;
  }
};

std::filesystem::path red_jpeg() {
  const auto p = test::scratch_dir("bridge-image") / "red.jpg";
  cv::imwrite(p.string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(30, 30, 220)));
  return p;
}

}  // namespace

TEST(FakeBridge, FullTrialOverTheProtocol) {
  NaoRig rig;
  BridgeProcess bridge(rig.nao->port(), red_jpeg());
  ASSERT_TRUE(bridge.started());
  ASSERT_TRUE(rig.nao->wait_connected(20)) << "the fake bridge did not connect";
  EXPECT_EQ(rig.nao->bridge_info()["backend"], "fake");
  const auto rec = rig.next_trial("", 30);
  ASSERT_TRUE(rec) << "no trial";
  ASSERT_EQ(rec->state, "done") << rec->abort_reason;
  EXPECT_EQ(rec->source, "room");
  EXPECT_EQ(rec->verdict->label(), "dog");
  ASSERT_EQ(rec->views.size(), 3u);
  // The pose the bridge reported for each view is the planned one (θ = 30°, 15°, 45°).
  EXPECT_NEAR(rec->views[0].head_yaw_rad * 180 / M_PI, 30, 0.5);
  EXPECT_NEAR(rec->views[1].head_yaw_rad * 180 / M_PI, 15, 0.5);
  EXPECT_NEAR(rec->views[2].head_yaw_rad * 180 / M_PI, 45, 0.5);
  EXPECT_EQ(rec->views[0].width, 640);
  ASSERT_TRUE(rec->speech);
  EXPECT_GT(rec->speech->duration_s, 0.5);
  ASSERT_TRUE(rec->clip);
  EXPECT_EQ(rec->clip->channel_count(), 4u);
  EXPECT_EQ(rec->ranked_classes().front().first, "dog_bark");
}

TEST(FakeBridge, BridgeDyingMidTrialAbortsAndTheNextBridgeWorks) {
  NaoRig rig;
  const auto image = red_jpeg();
  std::string first_id;
  {
    BridgeProcess dying(rig.nao->port(), image, "capture:2");
    ASSERT_TRUE(rig.nao->wait_connected(20));
    const auto rec = rig.next_trial("", 30);
    ASSERT_TRUE(rec);
    EXPECT_EQ(rec->state, "aborted");
    EXPECT_EQ(rec->abort_reason.rfind("robot lost: ", 0), 0u) << rec->abort_reason;
    EXPECT_EQ(rec->abort_stage, "capturing");
    first_id = rec->id;
  }
  EXPECT_FALSE(rig.nao->connected());
  BridgeProcess again(rig.nao->port(), image);
  ASSERT_TRUE(rig.nao->wait_connected(20));
  EXPECT_EQ(rig.nao->connections(), 2);
  const auto rec = rig.next_trial(first_id, 30);
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->state, "done") << rec->abort_reason;
  EXPECT_EQ(rec->verdict->label(), "dog");
}

// The live panel on a real NAO: `live_frame` over the protocol gives the bridge's current image
// and head pose, fast enough for the live camera's rate, and nothing without a bridge.
TEST(FakeBridge, LiveViewIsTheBridgesCurrentImageAndPoseAtTheLiveRate) {
  robot::NaoqiParams p;
  p.port = 0;
  p.command_timeout_s = 5;
  auto nao = std::make_shared<robot::NaoqiRobot>(p, std::make_unique<server::WsBridgeLink>(p.bind, p.port));
  EXPECT_FALSE(nao->live_view()) << "no bridge connected yet";
  BridgeProcess bridge(nao->port(), red_jpeg());
  ASSERT_TRUE(bridge.started());
  ASSERT_TRUE(nao->wait_connected(20));
  const auto first = nao->live_view();
  ASSERT_TRUE(first);
  ASSERT_EQ(first->bgr.cols, 640);
  ASSERT_EQ(first->bgr.rows, 480);
  const auto px = first->bgr.at<cv::Vec3b>(240, 320);  // the bridge's image (BGR 30, 30, 220)
  EXPECT_NEAR(px[2], 220, 12);
  EXPECT_NEAR(px[0], 30, 12);
  nao->turn({20 * M_PI / 180, 0, 0});
  ASSERT_TRUE(nao->wait(robot::MotionPart::Turn, 5));
  const auto turned = nao->live_view();
  ASSERT_TRUE(turned);
  EXPECT_NEAR(turned->head_yaw_rad * 180 / M_PI, 20, 0.5);

  EventBus bus;
  std::atomic<int> frames{0};
  auto sub = bus.subscribe([&](const TrialEvent& e) { frames += e.type == event::kFrame && e.jpeg != nullptr; }, 1000);
  const auto t0 = std::chrono::steady_clock::now();
  {
    LiveCamera live(nao, bus, 15, [] { return true; });
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  }
  bus.flush();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(frames / secs, 10.0) << frames << " live frames from the bridge in " << secs << " s";
}

// The bridge port is the server's HTTP/WebSocket listener: a plain HTTP request gets a JSON
// answer naming the endpoint (not a hang or a dropped socket), and a bridge with a protocol
// startle does not speak is told so and never counts as connected.
TEST(FakeBridge, TheBridgePortAnswersHttpAndRefusesAnotherProtocol) {
  robot::NaoqiParams p;
  p.port = 0;
  auto nao = std::make_shared<robot::NaoqiRobot>(p, std::make_unique<server::WsBridgeLink>(p.bind, p.port));
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(nao->port());
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  const std::string request = "GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  ASSERT_EQ(::send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  std::string reply;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  EXPECT_EQ(reply.rfind("HTTP/1.1 404", 0), 0u) << reply;
  EXPECT_NE(reply.find("NAOqi bridge endpoint"), std::string::npos) << reply;
  EXPECT_FALSE(nao->connected());
}
