// The one interface a trial drives, on the simulator and on NAO alike: a stream of 4-channel
// audio blocks, head/body turns, arm trajectories, camera captures, speech and joint state.
#pragma once
#include <functional>
#include <map>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/audio/audio_clip.hpp"

namespace startle::robot {

// The robot failed or went away (bridge disconnected, command refused). Trials abort with it.
class RobotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AudioBlock {
  double t_s = 0;          // robot clock (Robot::now_s()) of the block's first frame
  audio::AudioClip audio;  // 4 channels: front, rear, left, right
};
using AudioCallback = std::function<void(const AudioBlock&)>;

// A joint-space trajectory: key times (s, from the moment play() is called) and angles (rad).
struct JointTrajectory {
  std::vector<std::string> joint_names;
  std::vector<double> times_s;              // strictly increasing, first > 0
  std::vector<std::vector<double>> angles;  // [frame][joint]
  // Throws std::invalid_argument on inconsistent sizes, non-finite values or unsorted times.
  void validate() const;
  double duration_s() const { return times_s.empty() ? 0.0 : times_s.back(); }
};

// Where to point the head (and, beyond HeadYaw's reach, the whole body). Radians, + = left.
struct TurnTarget {
  double head_yaw_rad = 0;
  double head_pitch_rad = 0;
  double body_yaw_rad = 0;  // absolute body heading relative to the trial's start
};

struct CameraImage {
  cv::Mat bgr;
  double head_yaw_rad = 0, head_pitch_rad = 0, body_yaw_rad = 0;  // pose when the image was taken
  double t_s = 0;                                                 // robot clock
  double hfov_deg = 60.9, vfov_deg = 47.6;
};

struct JointState {
  double t_s = 0;
  std::map<std::string, double> angles;  // rad; "BodyYaw" holds the body heading
};

struct Speech {
  std::string text;
  std::filesystem::path wav;  // rendered speech (SimRobot); empty when the robot spoke it itself
  double duration_s = 0;
};

enum class MotionPart { Turn, Arms, All };

class Robot {
 public:
  virtual ~Robot() = default;
  virtual std::string kind() const = 0;  // "sim" | "naoqi"
  virtual bool connected() const = 0;
  virtual double now_s() const = 0;      // the clock of AudioBlock::t_s and JointState::t_s

  // Audio blocks arrive on the robot's own thread; the callback must return quickly.
  virtual void start_audio(AudioCallback callback) = 0;
  virtual void stop_audio() = 0;

  // Motion commands start the motion and return at once (head/body and arms use disjoint joints,
  // so a turn and a trajectory run concurrently). wait() blocks until that part is done or
  // the timeout passes (false). All throw RobotError when the robot is lost.
  virtual void turn(const TurnTarget& target) = 0;
  virtual void play(const JointTrajectory& trajectory) = 0;
  virtual bool wait(MotionPart part, double timeout_s) = 0;
  virtual CameraImage capture() = 0;                  // blocking
  // The camera's current view for a live display: quick, no capture delay, safe to call while a
  // trial runs; nullopt when this robot has none to give right now.
  virtual std::optional<CameraImage> live_view() { return std::nullopt; }
  virtual Speech say(const std::string& text) = 0;    // blocking until spoken
  virtual JointState state() const = 0;
  virtual void stop() = 0;                            // halt all motion now (e-stop)
};

}  // namespace startle::robot
