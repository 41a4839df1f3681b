#include "core/robot/sim_robot.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/robot/espeak.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::robot;

TEST(SimJoints, MovesAtTheVelocityLimit) {
  SimJoints j(nao_joint_specs());
  j.move_to("HeadYaw", 1.0, 0.0, 0.1);
  const double v = 8.26797;
  EXPECT_DOUBLE_EQ(j.angle("HeadYaw", 0.05), 0.0);           // start delay
  EXPECT_NEAR(j.angle("HeadYaw", 0.1 + 0.5 / v), 0.5, 1e-9);  // halfway at full speed
  EXPECT_NEAR(j.busy_until({"HeadYaw"}), 0.1 + 1.0 / v, 1e-12);
  EXPECT_DOUBLE_EQ(j.angle("HeadYaw", 10), 1.0);
  // Beyond the joint limit it stops at the limit.
  j.move_to("HeadYaw", 5.0, 10.0);
  EXPECT_DOUBLE_EQ(j.angle("HeadYaw", 20), 2.0857);
  EXPECT_THROW(j.move_to("Tail", 1.0, 0), RobotError);
}

TEST(SimJoints, TooFastTrajectoryIsExecutedLateNotFaster) {
  SimJoints j(nao_joint_specs());
  JointTrajectory t;
  t.joint_names = {"LShoulderPitch"};
  // From the initial 1.4 rad to -1.0 in 0.1 s would need 24 rad/s; the limit is 8.27 rad/s.
  t.times_s = {0.1, 0.2};
  t.angles = {{-1.0}, {-0.9}};
  const auto executed = j.follow(t, 0.0);
  const double reach = 2.4 / 8.26797;
  EXPECT_NEAR(executed[0], reach, 1e-9);
  EXPECT_NEAR(executed[1], reach + 0.1 / 8.26797, 1e-9);  // the next key also as soon as possible
  // Sampled velocity never exceeds the limit (finite differences).
  double prev = j.angle("LShoulderPitch", 0);
  for (double s = 0.001; s < 0.5; s += 0.001) {
    const double a = j.angle("LShoulderPitch", s);
    EXPECT_LE(std::fabs(a - prev) / 0.001, 8.26797 + 1e-6);
    prev = a;
  }
  t.times_s = {0.2, 0.1};
  EXPECT_THROW(j.follow(t, 0.0), std::invalid_argument);
}

namespace {
std::filesystem::path board(cv::Scalar c) {
  const auto dir = startle::test::scratch_dir("robot-board");
  cv::Mat img(100, 50, CV_8UC3, c);
  cv::imwrite((dir / "b.png").string(), img);
  return dir / "b.png";
}
cv::Rect red_box(const cv::Mat& img) {
  cv::Mat m;
  cv::inRange(img, cv::Scalar(0, 0, 200), cv::Scalar(40, 40, 255), m);
  return cv::boundingRect(m);
}
}  // namespace

TEST(SceneCamera, PlacesObjectsByPinholeProjection) {
  SceneCameraSpec spec;
  SceneObjectSpec o;
  o.object = "dog";
  o.photo = board({0, 0, 255});
  o.azimuth_deg = 20;
  o.distance_m = 2;
  o.height_m = 0.5;
  spec.objects = {o};
  SceneCamera cam(spec);
  const double fx = 320 / std::tan(60.9 / 2 * M_PI / 180), fy = 240 / std::tan(47.6 / 2 * M_PI / 180);
  // Looking at 10°: the object is 10° to the left of the centre.
  const auto img = cam.render(10);
  const auto r = red_box(img);
  ASSERT_GT(r.area(), 0);
  EXPECT_NEAR(r.x + r.width / 2.0, 320 - fx * std::tan(10 * M_PI / 180), 1.5);
  EXPECT_NEAR(r.height, fy * 0.5 / 2, 1.5);
  EXPECT_NEAR(r.width, fy * 0.5 / 2 * 0.5, 1.5);
  EXPECT_NEAR(r.y + r.height, 240 + fy * 0.46 / 2, 1.5);  // standing on the floor
  // Closer, bigger in proportion.
  spec.objects[0].distance_m = 1.5;
  EXPECT_NEAR(red_box(SceneCamera(spec).render(10)).height, fy * 0.5 / 1.5, 1.5);
  // Outside the field of view: not drawn.
  EXPECT_EQ(red_box(cam.render(-40)).area(), 0);
  EXPECT_EQ(red_box(cam.render(-160)).area(), 0);
  spec.objects[0].photo = "/nonexistent.png";
  EXPECT_THROW(SceneCamera{spec}, std::runtime_error);
}

TEST(SimRobot, CaptureReportsTheHeadPoseAndSayWritesSpeech) {
  SimRobotParams p;
  p.speed = 20;
  p.speech_dir = startle::test::scratch_dir("sim-speech");
  SceneCameraSpec spec;
  SimRobot robot(p, spec, {});
  robot.turn({0.5, 0.1, 0.2});
  EXPECT_TRUE(robot.wait(MotionPart::Turn, 5));
  const auto img = robot.capture();
  EXPECT_NEAR(img.head_yaw_rad, 0.5, 1e-9);
  EXPECT_NEAR(img.head_pitch_rad, 0.1, 1e-9);
  EXPECT_NEAR(img.body_yaw_rad, 0.2, 1e-9);
  EXPECT_EQ(img.bgr.cols, 640);
  JointTrajectory t{{"HeadYaw"}, {0.1}, {{0.0}}};
  EXPECT_THROW(robot.play(t), RobotError);  // the head belongs to turn()
  EXPECT_THROW(robot.emit_sound({0.1f}, 16000, {}), RobotError);  // no renderer
  const auto s = robot.say("I think it was the dog.");
  EXPECT_GT(s.duration_s, 0.5);
  EXPECT_LT(s.duration_s, 5);
  EXPECT_NEAR(wav_duration_s(s.wav), s.duration_s, 1e-12);
  EXPECT_THROW(robot.say(""), RobotError);
}

TEST(SimRobot, MicrophoneStreamCarriesEmittedSound) {
  SimRobotParams p;
  p.speed = 4;
  p.noise_dbfs = -80;
  SceneCameraSpec spec;
  SimRobot robot(p, spec, [](const std::vector<float>& mono, int sr, const SoundPlacement&) {
    startle::audio::AudioClip c;
    c.sample_rate = sr;
    c.channels.assign(4, mono);
    return c;
  });
  std::mutex m;
  std::vector<AudioBlock> blocks;
  robot.start_audio([&](const AudioBlock& b) {
    std::lock_guard l(m);
    blocks.push_back(b);
  });
  const double t_emit = robot.emit_sound(std::vector<float>(1600, 0.5f), 16000, {}, 0.05);
  // Until it has played out, sounds_end_s() is its last sample's time (0.1 s of audio).
  EXPECT_NEAR(robot.sounds_end_s(), t_emit + 0.1, 1.0 / 16000);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  EXPECT_GE(robot.sounds_end_s(), robot.now_s() - 1e-3);  // played out: now
  EXPECT_LE(robot.sounds_end_s(), robot.now_s() + 1e-3);
  robot.stop_audio();
  std::lock_guard l(m);
  ASSERT_GT(blocks.size(), 10u);
  double first_loud = -1;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (i) {
      EXPECT_NEAR(blocks[i].t_s - blocks[i - 1].t_s, 0.01, 1e-9);  // contiguous 10 ms blocks
    }
    const auto& ch = blocks[i].audio.channels[0];
    for (std::size_t k = 0; k < ch.size() && first_loud < 0; ++k)
      if (ch[k] > 0.4f) first_loud = blocks[i].t_s + static_cast<double>(k) / 16000;
  }
  EXPECT_NEAR(first_loud, t_emit, 1.0 / 16000);
}

TEST(Espeak, RejectsMalformedWav) {
  const auto dir = startle::test::scratch_dir("wav");
  std::ofstream(dir / "bad.wav") << "RIFF1234WAVEjunk";
  EXPECT_THROW(wav_duration_s(dir / "bad.wav"), std::runtime_error);
  EXPECT_THROW(wav_duration_s(dir / "missing.wav"), std::runtime_error);
  EspeakOptions o;
  o.program = "/nonexistent/espeak";
  EXPECT_THROW(render_speech("hello", dir / "x.wav", o), std::runtime_error);
}
