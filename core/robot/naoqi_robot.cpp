#include "core/robot/naoqi_robot.hpp"

#include <cmath>
#include <cstring>
#include <deque>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "core/audio/audio_io.hpp"

namespace startle::robot {
using nlohmann::json;

namespace {
constexpr std::uint8_t kAudio = 1, kImage = 2;
constexpr std::size_t kAudioHeader = 20, kImageHeader = 16;
std::uint32_t rd32(const std::uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24); }
double rd_f64(const std::uint8_t* p) {
  std::uint64_t u = 0;
  for (int i = 7; i >= 0; --i) u = (u << 8) | p[i];
  double d;
  std::memcpy(&d, &u, sizeof d);
  return d;
}
}  // namespace

NaoqiRobot::NaoqiRobot(NaoqiParams params, std::unique_ptr<BridgeLink> link)
    : params_(std::move(params)), link_(std::move(link)), start_(std::chrono::steady_clock::now()) {
  if (!link_) throw RobotError("naoqi bridge: no transport");
  port_ = link_->port();
  link_->start({[this](const std::string& t) { on_text(t); },
                [this](const std::uint8_t* d, std::size_t n) { on_binary(d, n); },
                [this](const std::string& r) { on_disconnect(r); }});
  spdlog::info("naoqi bridge: waiting for the bridge on ws://{}:{}/", params_.bind, port_);
}

NaoqiRobot::~NaoqiRobot() { link_->stop(); }

double NaoqiRobot::now_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

bool NaoqiRobot::wait_connected(double timeout_s) {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return connected_.load(); });
}

json NaoqiRobot::bridge_info() const {
  std::lock_guard lock(mutex_);
  return hello_;
}

void NaoqiRobot::on_text(const std::string& text) {
  const json m = json::parse(text);
  const std::string type = m.at("type").get<std::string>();
  std::lock_guard lock(mutex_);
  if (type == "hello") {
    if (m.value("protocol", 0) != 1) {
      link_->send_text(json{{"type", "error"}, {"message", "unsupported protocol; startle speaks 1"}}.dump());
      return;
    }
    hello_ = m;
    lost_reason_.clear();
    turn_busy_ = play_busy_ = false;
    connected_ = true;
    ++connections_;
    live_unsupported_ = false;  // a new bridge may well have them
    link_->send_text(json{{"type", "welcome"}, {"protocol", 1}}.dump());
    spdlog::info("naoqi bridge connected: {}", m.dump());
    cv_.notify_all();
    return;
  }
  const std::int64_t id = m.value("id", std::int64_t{0});
  if (type == "done" || (type == "error" && (id == turn_id_ || id == play_id_) && !waiting_.count(id))) {
    if (id == turn_id_) turn_busy_ = false;
    if (id == play_id_) play_busy_ = false;
    if (type == "error") spdlog::warn("naoqi bridge: motion {} failed: {}", id, m.value("message", ""));
    cv_.notify_all();
    return;
  }
  if (type == "image") {
    image_meta_[id] = m;
    return;
  }
  const auto it = waiting_.find(id);
  if (it != waiting_.end()) {
    it->second = Reply{m, nullptr};
    cv_.notify_all();
  }
}

void NaoqiRobot::on_binary(const std::uint8_t* d, std::size_t n) {
  if (n < 1) return;
  if (d[0] == kImage) {
    if (n < kImageHeader) throw std::runtime_error("short image message");
    const std::int64_t id = rd32(d + 4);
    const std::uint32_t len = rd32(d + 8);
    if (len != n - kImageHeader) throw std::runtime_error("image length does not match its header");
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(d + kImageHeader, d + n);
    std::lock_guard lock(mutex_);
    const auto it = waiting_.find(id);
    const auto meta = image_meta_.find(id);
    if (it == waiting_.end() || meta == image_meta_.end()) {
      if (meta != image_meta_.end()) image_meta_.erase(meta);  // an image that came after its caller gave up
      return;
    }
    it->second = Reply{meta->second, std::move(bytes)};
    it->second->message["format_byte"] = d[1];
    image_meta_.erase(meta);
    cv_.notify_all();
    return;
  }
  if (d[0] != kAudio) throw std::runtime_error("unknown binary message kind " + std::to_string(d[0]));
  if (n < kAudioHeader) throw std::runtime_error("short audio message");
  const int channels = d[1];
  const std::uint32_t rate = rd32(d + 4), frames = rd32(d + 8);
  const double robot_t = rd_f64(d + 12);
  if (channels != 4) throw std::runtime_error("audio must have 4 channels");
  if (rate < 8000 || rate > 96000 || frames == 0 || frames > rate) throw std::runtime_error("audio block header out of range");
  if (n != kAudioHeader + static_cast<std::size_t>(frames) * 4 * 2) throw std::runtime_error("audio length does not match its header");
  AudioBlock block;
  block.audio.sample_rate = static_cast<int>(rate);
  block.audio.channels.assign(4, std::vector<float>(frames));
  const std::uint8_t* p = d + kAudioHeader;
  for (std::uint32_t f = 0; f < frames; ++f)
    for (int c = 0; c < 4; ++c, p += 2)
      block.audio.channels[static_cast<std::size_t>(c)][f] = static_cast<float>(static_cast<std::int16_t>(p[0] | (p[1] << 8))) / 32768.0f;
  if (static_cast<int>(rate) != params_.sample_rate) block.audio = audio::resample(block.audio, params_.sample_rate);
  const double duration = static_cast<double>(frames) / rate;
  std::lock_guard lock(audio_mutex_);
  // Contiguous blocks keep sample-accurate times on startle's clock; a gap in the robot's
  // timestamps re-anchors the stream at the arrival time.
  if (!have_origin_ || std::fabs(robot_t - last_robot_t_ - duration) > 0.05) {
    stream_origin_s_ = now_s() - duration;
    frames_seen_ = 0;
    have_origin_ = true;
  }
  block.t_s = stream_origin_s_ + static_cast<double>(frames_seen_) / params_.sample_rate;
  frames_seen_ += static_cast<std::int64_t>(block.audio.frames());
  last_robot_t_ = robot_t;
  if (audio_cb_) audio_cb_(block);
}

void NaoqiRobot::on_disconnect(const std::string& reason) {
  spdlog::warn("naoqi bridge disconnected: {}", reason);
  std::lock_guard lock(mutex_);
  connected_ = false;
  lost_reason_ = reason;
  turn_busy_ = play_busy_ = false;
  image_meta_.clear();
  cv_.notify_all();
  std::lock_guard alock(audio_mutex_);
  have_origin_ = false;
}

NaoqiRobot::Reply NaoqiRobot::call(json command, double timeout_s) const {
  std::unique_lock lock(mutex_);
  if (!connected_) throw RobotError("bridge not connected" + (lost_reason_.empty() ? std::string() : " (" + lost_reason_ + ")"));
  const std::int64_t id = next_id_++;
  command["id"] = id;
  waiting_[id] = std::nullopt;
  const std::string type = command["type"];
  auto* self = const_cast<NaoqiRobot*>(this);
  if (type == "turn") {
    self->turn_id_ = id;
    self->turn_busy_ = true;
  } else if (type == "play") {
    self->play_id_ = id;
    self->play_busy_ = true;
  }
  if (!link_->send_text(command.dump())) {
    waiting_.erase(id);
    throw RobotError("bridge not connected (" + type + " not sent)");
  }
  const bool got = cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                [&] { return waiting_[id].has_value() || !connected_; });
  auto reply = std::move(waiting_[id]);
  waiting_.erase(id);
  if (!connected_) throw RobotError("bridge disconnected during " + type + ": " + lost_reason_);
  if (!got || !reply) throw RobotError("no reply to " + type + " within " + std::to_string(timeout_s) + " s");
  if (reply->message.value("type", "") == "error")
    throw RobotError(type + " failed on the robot: " + reply->message.value("message", "?"));
  return std::move(*reply);
}

void NaoqiRobot::start_audio(AudioCallback callback) {
  std::lock_guard lock(audio_mutex_);
  audio_cb_ = std::move(callback);
}

void NaoqiRobot::stop_audio() {
  std::lock_guard lock(audio_mutex_);
  audio_cb_ = nullptr;
}

void NaoqiRobot::turn(const TurnTarget& t) {
  call({{"type", "turn"}, {"head_yaw", t.head_yaw_rad}, {"head_pitch", t.head_pitch_rad}, {"body_yaw", t.body_yaw_rad}},
       params_.command_timeout_s);
}

void NaoqiRobot::play(const JointTrajectory& traj) {
  try {
    traj.validate();
  } catch (const std::invalid_argument& e) {
    throw RobotError(std::string("play(): ") + e.what());
  }
  // ALMotion.angleInterpolation form: one angle list and one time list per joint.
  json angles = json::array(), times = json::array();
  for (std::size_t j = 0; j < traj.joint_names.size(); ++j) {
    json a = json::array();
    for (const auto& frame : traj.angles) a.push_back(frame[j]);
    angles.push_back(a);
    times.push_back(traj.times_s);
  }
  call({{"type", "play"}, {"names", traj.joint_names}, {"angles", angles}, {"times", times}}, params_.command_timeout_s);
}

bool NaoqiRobot::wait(MotionPart part, double timeout_s) {
  std::unique_lock lock(mutex_);
  auto idle = [&] {
    if (part == MotionPart::Turn) return !turn_busy_;
    if (part == MotionPart::Arms) return !play_busy_;
    return !turn_busy_ && !play_busy_;
  };
  const bool ok = cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return idle() || !connected_; });
  if (!connected_) throw RobotError("bridge disconnected: " + lost_reason_);
  return ok;
}

CameraImage NaoqiRobot::image_from(const Reply& reply, const std::string& what) const {
  if (!reply.binary) throw RobotError(what + ": no image data");
  const auto& m = reply.message;
  CameraImage img;
  const int w = m.value("width", 0), h = m.value("height", 0);
  if (reply.message.value("format_byte", 0) == 1) {  // raw RGB from ALVideoDevice
    if (w <= 0 || h <= 0 || w > 4096 || h > 4096 || reply.binary->size() != static_cast<std::size_t>(w) * h * 3)
      throw RobotError(what + ": raw image size does not match width x height x 3");
    cv::Mat rgb(h, w, CV_8UC3, reply.binary->data());
    cv::cvtColor(rgb, img.bgr, cv::COLOR_RGB2BGR);
  } else {
    img.bgr = cv::imdecode(*reply.binary, cv::IMREAD_COLOR);
    if (img.bgr.empty()) throw RobotError(what + ": undecodable JPEG");
  }
  img.head_yaw_rad = m.value("head_yaw", 0.0);
  img.head_pitch_rad = m.value("head_pitch", 0.0);
  img.body_yaw_rad = m.value("body_yaw", 0.0);
  img.hfov_deg = m.value("hfov_deg", 60.9);
  img.vfov_deg = m.value("vfov_deg", 47.6);
  img.t_s = now_s();
  return img;
}

CameraImage NaoqiRobot::capture() { return image_from(call({{"type", "capture"}}, params_.command_timeout_s), "capture"); }

std::optional<CameraImage> NaoqiRobot::live_view() {
  // A live frame is worth nothing late: a short timeout keeps the live camera's thread from
  // queueing behind a slow robot, and a bridge that predates live frames is asked once only.
  if (!connected_ || live_unsupported_) return std::nullopt;
  try {
    return image_from(call({{"type", "live_frame"}}, kLiveFrameTimeoutS), "live frame");
  } catch (const RobotError& e) {
    if (std::string(e.what()).find("unknown command") != std::string::npos) {
      live_unsupported_ = true;
      spdlog::warn("naoqi bridge: no live frames ({}); update bridge/startle_bridge.py", e.what());
    }
    return std::nullopt;
  }
}

Speech NaoqiRobot::say(const std::string& text) {
  if (text.empty()) throw RobotError("nothing to say");
  const auto reply = call({{"type", "say"}, {"text", text}}, params_.command_timeout_s + 0.1 * static_cast<double>(text.size()));
  Speech s;
  s.text = text;
  s.duration_s = reply.message.value("duration_s", 0.0);
  return s;
}

JointState NaoqiRobot::state() const {
  const auto reply = call({{"type", "state"}}, params_.command_timeout_s);
  JointState s;
  s.t_s = now_s();
  for (const auto& [name, v] : reply.message.at("angles").items()) s.angles[name] = v.get<double>();
  return s;
}

void NaoqiRobot::stop() {
  call({{"type", "stop"}}, params_.command_timeout_s);
  std::lock_guard lock(mutex_);
  turn_busy_ = play_busy_ = false;
  cv_.notify_all();
}

}  // namespace startle::robot
