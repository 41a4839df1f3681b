// SimRobot, the embedded default robot: joints at NAO's velocity limits, a 4-microphone stream
// into which scenario sounds are rendered from their direction over room noise, a camera that
// composes the scene for the current head direction, and speech rendered with espeak-ng.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

#include "core/robot/espeak.hpp"
#include "core/robot/robot.hpp"
#include "core/robot/scene_camera.hpp"
#include "core/robot/sim_joints.hpp"

namespace startle::robot {

// Where a sound comes from, relative to the head at the moment it is emitted.
struct SoundPlacement {
  double azimuth_deg = 0, elevation_deg = 0, distance_m = 2;
  double rt60_s = 0;                                        // 0: anechoic
  double snr_db = std::numeric_limits<double>::infinity();  // against the renderer's own noise
  std::uint64_t seed = 0;
};

// Renders a mono clip onto the four microphones (core/audio's mic-array simulator in the product).
using SoundRenderer =
    std::function<audio::AudioClip(const std::vector<float>& mono, int sample_rate, const SoundPlacement&)>;

struct SimRobotParams {
  double speed = 1.0;                 // simulated seconds per wall-clock second (tests run faster)
  int sample_rate = 16000;
  int block_frames = 160;             // 10 ms audio blocks
  double noise_dbfs = -65;            // RMS of the microphones' background noise
  std::uint64_t seed = 1;
  double capture_delay_s = 0.05;      // exposure + transfer of one image
  double motion_start_delay_s = 0.02; // command to first joint movement
  bool speech_blocks = true;          // say() waits for the speech's duration
  std::filesystem::path speech_dir;   // where say() writes WAVs (default: a temp dir)
  EspeakOptions espeak;
  std::map<std::string, JointSpec> joints = nao_joint_specs();
};

class SimRobot : public Robot {
 public:
  SimRobot(SimRobotParams params, SceneCameraSpec scene, SoundRenderer renderer);
  ~SimRobot() override;

  std::string kind() const override { return "sim"; }
  bool connected() const override { return true; }
  double now_s() const override;
  void start_audio(AudioCallback callback) override;
  void stop_audio() override;
  void turn(const TurnTarget& target) override;
  void play(const JointTrajectory& trajectory) override;
  bool wait(MotionPart part, double timeout_s) override;
  CameraImage capture() override;
  std::optional<CameraImage> live_view() override;  // what the head sees now, rendered
  Speech say(const std::string& text) override;
  JointState state() const override;
  void stop() override;

  // Replaces the scene the camera sees (a new scenario).
  void set_scene(SceneCameraSpec scene);
  // Mixes `mono` (rendered from `placement` relative to the current head direction) into the
  // microphone stream `delay_s` from now; returns the robot time of its first sample.
  double emit_sound(const std::vector<float>& mono, int sample_rate, const SoundPlacement& placement, double delay_s = 0.05);
  // Robot time at which every sound emitted so far has played out (now, if none is playing).
  double sounds_end_s() const;
  // Head, arms and body back to the initial pose (instantly; between trials).
  void reset_pose();
  // Background noise level of the microphones (a scenario's room).
  void set_noise_dbfs(double dbfs) { noise_dbfs_ = dbfs; }
  // Key times at which the last trajectory was actually executed (velocity limits may delay it).
  std::vector<double> last_executed_times() const;
  const SimRobotParams& params() const { return params_; }

 private:
  void audio_loop();
  CameraImage render_view() const;  // the current head direction's view, at once
  void sleep_sim(double seconds) const;
  std::vector<std::string> joints_of(MotionPart part) const;

  SimRobotParams params_;
  SoundRenderer renderer_;
  std::chrono::steady_clock::time_point start_;
  std::unique_ptr<SimJoints> joints_;
  mutable std::mutex scene_mutex_;
  std::shared_ptr<const SceneCamera> camera_;

  struct Pending { std::int64_t start_frame; audio::AudioClip clip; };
  mutable std::mutex audio_mutex_;
  std::deque<Pending> pending_;
  std::int64_t next_frame_ = 0;  // first frame of the next block
  AudioCallback callback_;
  std::thread audio_thread_;
  std::atomic<bool> audio_running_{false};
  std::mt19937_64 noise_rng_;
  std::atomic<double> noise_dbfs_;

  mutable std::mutex exec_mutex_;
  std::vector<double> last_executed_;
  std::atomic<int> speech_counter_{0};
  std::string speech_tag_;  // start time and pid, in the speech files' names
};

}  // namespace startle::robot
