#include "core/robot/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "core/util/utc_time.hpp"

namespace startle::robot {
namespace {
const std::vector<std::string> kTurnJoints = {"HeadYaw", "HeadPitch", "BodyYaw"};
constexpr double kRad = 180.0 / M_PI;
}  // namespace

SimRobot::SimRobot(SimRobotParams params, SceneCameraSpec scene, SoundRenderer renderer)
    : params_(std::move(params)), renderer_(std::move(renderer)), start_(std::chrono::steady_clock::now()),
      joints_(std::make_unique<SimJoints>(params_.joints)),
      camera_(std::make_shared<const SceneCamera>(std::move(scene))), noise_rng_(params_.seed), noise_dbfs_(params_.noise_dbfs) {
  if (!(params_.speed > 0 && params_.speed <= 1000)) throw std::invalid_argument("sim speed must be in (0, 1000]");
  if (params_.sample_rate < 8000 || params_.sample_rate > 96000) throw std::invalid_argument("sim sample rate must be 8..96 kHz");
  if (params_.block_frames < 16 || params_.block_frames > params_.sample_rate) throw std::invalid_argument("bad audio block size");
  for (const char* j : {"HeadYaw", "HeadPitch", "BodyYaw"})
    if (!joints_->has(j)) throw std::invalid_argument(std::string("sim joints lack ") + j);
  if (params_.speech_dir.empty())
    params_.speech_dir = std::filesystem::temp_directory_path() / ("startle-speech-" + std::to_string(::getpid()));
  speech_tag_ = utc_now(kUtcCompact) + "-" + std::to_string(::getpid());
}

SimRobot::~SimRobot() { stop_audio(); }

double SimRobot::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() * params_.speed;
}

void SimRobot::sleep_sim(double seconds) const {
  if (seconds > 0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds / params_.speed));
}

void SimRobot::start_audio(AudioCallback callback) {
  stop_audio();
  {
    std::lock_guard lock(audio_mutex_);
    callback_ = std::move(callback);
    next_frame_ = static_cast<std::int64_t>(std::floor(now_s() * params_.sample_rate));
  }
  audio_running_ = true;
  audio_thread_ = std::thread([this] { audio_loop(); });
}

void SimRobot::stop_audio() {
  audio_running_ = false;
  if (audio_thread_.joinable()) audio_thread_.join();
}

void SimRobot::audio_loop() {
  const double sr = params_.sample_rate;
  const auto n = static_cast<std::size_t>(params_.block_frames);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  while (audio_running_) {
    const float sigma = static_cast<float>(std::pow(10.0, noise_dbfs_.load() / 20.0));
    AudioBlock block;
    AudioCallback cb;
    {
      std::unique_lock lock(audio_mutex_);
      const std::int64_t f0 = next_frame_;
      // A block is delivered once its last sample has "happened".
      const double due = static_cast<double>(f0 + static_cast<std::int64_t>(n)) / sr;
      lock.unlock();
      const double wait = due - now_s();
      if (wait > 0) sleep_sim(std::min(wait, 0.05));
      if (now_s() < due) continue;
      lock.lock();
      block.t_s = static_cast<double>(f0) / sr;
      block.audio.sample_rate = params_.sample_rate;
      block.audio.channels.assign(4, std::vector<float>(n));
      for (auto& ch : block.audio.channels)
        for (auto& v : ch) v = sigma * gauss(noise_rng_);
      for (auto it = pending_.begin(); it != pending_.end();) {
        const auto& clip = it->clip;
        const std::int64_t end = it->start_frame + static_cast<std::int64_t>(clip.frames());
        const std::int64_t lo = std::max(f0, it->start_frame), hi = std::min(f0 + static_cast<std::int64_t>(n), end);
        for (std::size_t c = 0; c < 4 && c < clip.channel_count(); ++c)
          for (std::int64_t f = lo; f < hi; ++f)
            block.audio.channels[c][static_cast<std::size_t>(f - f0)] += clip.channels[c][static_cast<std::size_t>(f - it->start_frame)];
        it = end <= f0 + static_cast<std::int64_t>(n) ? pending_.erase(it) : std::next(it);
      }
      for (auto& ch : block.audio.channels)
        for (auto& v : ch) v = std::clamp(v, -1.0f, 1.0f);
      next_frame_ = f0 + static_cast<std::int64_t>(n);
      cb = callback_;
    }
    if (cb) {
      try {
        cb(block);
      } catch (const std::exception& e) {
        spdlog::error("sim audio consumer failed: {}", e.what());
      }
    }
  }
}

double SimRobot::emit_sound(const std::vector<float>& mono, int sample_rate, const SoundPlacement& placement, double delay_s) {
  if (!renderer_) throw RobotError("this SimRobot has no sound renderer");
  if (mono.empty()) throw RobotError("cannot emit an empty sound");
  audio::AudioClip clip = renderer_(mono, sample_rate, placement);
  if (clip.sample_rate != params_.sample_rate || clip.channel_count() != 4)
    throw RobotError("sound renderer must return 4 channels at the robot's sample rate");
  std::lock_guard lock(audio_mutex_);
  const auto start = std::max(next_frame_, static_cast<std::int64_t>(std::ceil((now_s() + std::max(0.0, delay_s)) * params_.sample_rate)));
  pending_.push_back({start, std::move(clip)});
  return static_cast<double>(start) / params_.sample_rate;
}

double SimRobot::sounds_end_s() const {
  std::lock_guard lock(audio_mutex_);
  double end = now_s();
  for (const auto& p : pending_)
    end = std::max(end, static_cast<double>(p.start_frame + static_cast<std::int64_t>(p.clip.frames())) / params_.sample_rate);
  return end;
}

void SimRobot::turn(const TurnTarget& target) {
  const double now = now_s();
  joints_->move_to("HeadYaw", target.head_yaw_rad, now, params_.motion_start_delay_s);
  joints_->move_to("HeadPitch", target.head_pitch_rad, now, params_.motion_start_delay_s);
  joints_->move_to("BodyYaw", target.body_yaw_rad, now, params_.motion_start_delay_s);
}

void SimRobot::play(const JointTrajectory& trajectory) {
  for (const auto& j : trajectory.joint_names)
    if (std::find(kTurnJoints.begin(), kTurnJoints.end(), j) != kTurnJoints.end())
      throw RobotError("play(): trajectory must not drive the head/body joints (" + j + ")");
  try {
    auto executed = joints_->follow(trajectory, now_s(), params_.motion_start_delay_s);
    std::lock_guard lock(exec_mutex_);
    last_executed_ = std::move(executed);
  } catch (const std::invalid_argument& e) {
    throw RobotError(std::string("play(): ") + e.what());
  }
}

std::vector<std::string> SimRobot::joints_of(MotionPart part) const {
  if (part == MotionPart::Turn) return kTurnJoints;
  std::vector<std::string> out;
  for (const auto& [name, spec] : joints_->specs())
    if (part == MotionPart::All || std::find(kTurnJoints.begin(), kTurnJoints.end(), name) == kTurnJoints.end())
      out.push_back(name);
  return out;
}

bool SimRobot::wait(MotionPart part, double timeout_s) {
  const double until = joints_->busy_until(joints_of(part));
  const double now = now_s();
  if (until <= now) return true;
  if (until - now > timeout_s) {
    sleep_sim(timeout_s);
    return false;
  }
  sleep_sim(until - now);
  while (now_s() < until) std::this_thread::yield();
  return true;
}

CameraImage SimRobot::capture() {
  sleep_sim(params_.capture_delay_s);
  return render_view();
}

std::optional<CameraImage> SimRobot::live_view() { return render_view(); }

CameraImage SimRobot::render_view() const {
  const double t = now_s();
  CameraImage img;
  img.t_s = t;
  img.head_yaw_rad = joints_->angle("HeadYaw", t);
  img.head_pitch_rad = joints_->angle("HeadPitch", t);
  img.body_yaw_rad = joints_->angle("BodyYaw", t);
  std::shared_ptr<const SceneCamera> cam;
  {
    std::lock_guard lock(scene_mutex_);
    cam = camera_;
  }
  img.hfov_deg = cam->spec().camera.hfov_deg;
  img.vfov_deg = cam->spec().camera.vfov_deg;
  img.bgr = cam->render((img.body_yaw_rad + img.head_yaw_rad) * kRad, img.head_pitch_rad);
  return img;
}

Speech SimRobot::say(const std::string& text) {
  Speech s;
  s.text = text;
  // Named by this robot's start time too: a restarted server keeps the earlier files.
  s.wav = params_.speech_dir / ("speech-" + speech_tag_ + "-" + std::to_string(speech_counter_++) + ".wav");
  try {
    s.duration_s = render_speech(text, s.wav, params_.espeak);
  } catch (const std::runtime_error& e) {
    throw RobotError(std::string("say(): ") + e.what());
  }
  if (params_.speech_blocks) sleep_sim(s.duration_s);
  return s;
}

JointState SimRobot::state() const {
  JointState s;
  s.t_s = now_s();
  s.angles = joints_->angles(s.t_s);
  return s;
}

void SimRobot::stop() { joints_->halt(now_s()); }

void SimRobot::set_scene(SceneCameraSpec scene) {
  auto cam = std::make_shared<const SceneCamera>(std::move(scene));
  std::lock_guard lock(scene_mutex_);
  camera_ = std::move(cam);
}

void SimRobot::reset_pose() { joints_->reset(now_s()); }

std::vector<double> SimRobot::last_executed_times() const {
  std::lock_guard lock(exec_mutex_);
  return last_executed_;
}

}  // namespace startle::robot
