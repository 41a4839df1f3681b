// NaoqiRobot: startle's side of the NAOqi bridge (bridge/startle_bridge.py). startle listens on a
// WebSocket port; the bridge, running next to NAOqi, connects, streams 4-channel audio and
// camera images, and executes turn/motion/speech commands. Protocol: bridge/PROTOCOL.md. The
// transport is a BridgeLink (the server's WebSocket code provides it: server/robot_link/).
#pragma once
#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "core/robot/bridge_link.hpp"
#include "core/robot/robot.hpp"

namespace startle::robot {

struct NaoqiParams {
  std::string bind = "127.0.0.1";  // where the link listens (for messages; the link binds it)
  unsigned short port = 9560;      // 0: any free port (see NaoqiRobot::port())
  double command_timeout_s = 10;   // a command without a reply within this -> RobotError
  int sample_rate = 16000;         // audio is resampled to this for the pipeline
};

class NaoqiRobot : public Robot {
 public:
  // Starts the link (listening for the bridge); throws RobotError without one.
  NaoqiRobot(NaoqiParams params, std::unique_ptr<BridgeLink> link);
  ~NaoqiRobot() override;

  unsigned short port() const { return port_; }
  // Blocks until a bridge has connected and said hello (true) or the timeout passed.
  bool wait_connected(double timeout_s);
  nlohmann::json bridge_info() const;  // the bridge's hello message
  int connections() const { return connections_; }

  std::string kind() const override { return "naoqi"; }
  bool connected() const override { return connected_; }
  double now_s() const override;
  void start_audio(AudioCallback callback) override;
  void stop_audio() override;
  void turn(const TurnTarget& target) override;
  void play(const JointTrajectory& trajectory) override;
  bool wait(MotionPart part, double timeout_s) override;
  CameraImage capture() override;
  // The bridge's current camera image ("live_frame": no settle delay, JPEG); nullopt when not
  // connected, when the bridge does not answer within kLiveFrameTimeoutS, or predates live frames.
  std::optional<CameraImage> live_view() override;
  static constexpr double kLiveFrameTimeoutS = 0.5;
  Speech say(const std::string& text) override;
  JointState state() const override;
  void stop() override;

 private:
  struct Reply {
    nlohmann::json message;
    std::shared_ptr<std::vector<std::uint8_t>> binary;
  };
  // Sends a command and waits for its reply ("ack" for motions, the result otherwise).
  Reply call(nlohmann::json command, double timeout_s) const;
  CameraImage image_from(const Reply& reply, const std::string& what) const;  // decodes an image reply
  void on_text(const std::string& text);
  void on_binary(const std::uint8_t* data, std::size_t size);
  void on_disconnect(const std::string& reason);

  NaoqiParams params_;
  std::unique_ptr<BridgeLink> link_;
  unsigned short port_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> connected_{false};
  std::atomic<int> connections_{0};

  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  nlohmann::json hello_;
  mutable std::int64_t next_id_ = 1;
  mutable std::map<std::int64_t, std::optional<Reply>> waiting_;
  std::map<std::int64_t, nlohmann::json> image_meta_;
  std::int64_t turn_id_ = 0, play_id_ = 0;  // the command whose "done" ends that motion
  bool turn_busy_ = false, play_busy_ = false;
  std::string lost_reason_;
  std::atomic<bool> live_unsupported_{false};

  std::mutex audio_mutex_;
  AudioCallback audio_cb_;
  bool have_origin_ = false;
  double stream_origin_s_ = 0;
  double last_robot_t_ = 0;
  std::int64_t frames_seen_ = 0;
};

}  // namespace startle::robot
