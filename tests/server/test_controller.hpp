// A TrialController for the server tests: it runs a trial on its own thread and publishes the
// same event sequence the fear module does (trial_started … three captured views with real
// JPEGs and their detections … verdict, speech, timings, trial_done), honouring stop/estop.
#pragma once
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/pipeline/event_bus.hpp"
#include "server/api/trial_controller.hpp"

namespace startle::test {

inline std::shared_ptr<const std::vector<std::uint8_t>> make_jpeg(int width, int height, int seed) {
  cv::Mat img(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>((x + seed * 7) & 0xff), static_cast<uchar>((y * 2) & 0xff),
                                          static_cast<uchar>((x ^ y ^ seed) & 0xff));
  cv::circle(img, {width / 2, height / 2}, height / 4, cv::Scalar(20, 200, 40), -1);
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", img, out, {cv::IMWRITE_JPEG_QUALITY, 80});
  return std::make_shared<const std::vector<std::uint8_t>>(std::move(out));
}

class TestController : public server::TrialController {
 public:
  explicit TestController(pipeline::EventBus& bus, std::chrono::milliseconds step = std::chrono::milliseconds(5))
      : bus_(bus), step_(step) {}
  ~TestController() override { shutdown(); }

  nlohmann::json state() const override {
    std::lock_guard lock(mutex_);
    return {{"state", running_ ? "reacting" : (armed_ ? "armed" : "idle")},
            {"armed", armed_},
            {"trial", running_ ? nlohmann::json(trial_) : nlohmann::json(nullptr)},
            {"fear_class_mode", mode_.mode},
            {"fixed_class", mode_.fixed_class},
            {"sensitivity", sensitivity_}};
  }
  std::vector<std::string> fear_classes() const override { return {"protect_head", "step_back", "cover_face"}; }

  std::string run_scenario(const std::filesystem::path& file, const server::RunOptions& o) override {
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    auto s = nlohmann::json::parse(ss.str(), nullptr, false);
    if (s.is_discarded() || !s.is_object()) throw server::ControlError(server::ControlError::Kind::invalid, "bad scenario");
    // The scenario file format (sound.azimuth_deg), or the fixtures' flat shorthand.
    const double azimuth = s.contains("sound") && s["sound"].is_object() ? s["sound"].value("azimuth_deg", 0.0)
                                                                        : s.value("azimuth_deg", 0.0);
    return start(file.stem().string() == "scenario" ? file.parent_path().filename().string() : file.stem().string(),
                 azimuth, s.value("expected_verdict", "dog"), o.seed.value_or(1));
  }

  std::string trigger(const server::TriggerRequest& r) override {
    if (r.sound_bytes.size() < 4 || r.sound_bytes.substr(0, 4) != "RIFF")
      throw server::ControlError(server::ControlError::Kind::invalid, "the sound is not a WAV file");
    last_trigger_bytes_ = r.sound_bytes.size();
    return start("trigger", r.azimuth_deg, "not in view", r.options.seed.value_or(1));
  }

  void arm() override { set([&] { armed_ = true; }); }
  void disarm() override { set([&] { armed_ = false; }); }
  void stop(const std::string& reason) override {
    std::lock_guard lock(mutex_);
    stop_reason_ = reason;
    cv_.notify_all();
  }
  void estop() override {
    stop("emergency stop");
    set([&] { armed_ = false; });
  }
  void set_fear_class_mode(const server::FearClassMode& m) override { set([&] { mode_ = m; }); }
  void set_sensitivity(double v) override { set([&] { sensitivity_ = v; }); }
  void shutdown() override {
    stop("server shutting down");
    if (worker_.joinable()) worker_.join();
  }

  std::size_t last_trigger_bytes() const { return last_trigger_bytes_; }
  int trials_started() const { return started_count_.load(); }

 private:
  template <class F>
  void set(F f) {
    {
      std::lock_guard lock(mutex_);
      f();
    }
    publish_state();
  }

  template <typename P>
  void publish(const std::string& trial, P payload, std::shared_ptr<const std::vector<std::uint8_t>> jpeg = nullptr) {
    auto e = pipeline::make_event(trial, elapsed(), std::move(payload));
    e.jpeg = std::move(jpeg);
    bus_.publish(std::move(e));
  }
  void publish_state() {
    pipeline::payload::State s;
    {
      std::lock_guard lock(mutex_);
      s.state = running_ ? "reacting" : (armed_ ? "armed" : "idle");
      s.armed = armed_;
    }
    s.robot = "test";
    publish("", s);
  }
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

  std::string start(const std::string& scenario, double azimuth, const std::string& verdict, std::uint64_t seed) {
    std::string id;
    {
      std::lock_guard lock(mutex_);
      if (running_) throw server::ControlError(server::ControlError::Kind::busy, "a trial is running");
      id = "t-test-" + std::to_string(++counter_);
      running_ = true;
      trial_ = id;
      stop_reason_.clear();
    }
    ++started_count_;
    if (worker_.joinable()) worker_.join();
    t0_ = std::chrono::steady_clock::now();
    worker_ = std::thread([this, id, scenario, azimuth, verdict, seed] { run(id, scenario, azimuth, verdict, seed); });
    return id;
  }

  // Waits one step; false when the trial was stopped meanwhile.
  bool step() {
    std::unique_lock lock(mutex_);
    return !cv_.wait_for(lock, step_, [this] { return !stop_reason_.empty(); });
  }

  void run(const std::string& id, const std::string& scenario, double azimuth, const std::string& verdict,
           std::uint64_t seed) {
    auto finish = [&](bool ok) {
      std::string reason;
      {
        std::lock_guard lock(mutex_);
        reason = stop_reason_;
      }
      namespace payload = pipeline::payload;
      if (ok) {
        payload::TrialDone d;
        d.verdict = verdict;
        d.sentence = sentence(verdict);
        d.timings.onset_to_first_command_ms = 7.5;
        publish(id, d);
      } else {
        publish(id, payload::TrialAborted{reason, "reacting"});
      }
      {
        std::lock_guard lock(mutex_);
        running_ = false;
      }
      publish_state();
    };
    namespace payload = pipeline::payload;
    payload::TrialStarted started;
    started.scenario = scenario;
    started.seed = seed;
    started.robot = "test";
    publish(id, started);
    publish_state();
    payload::SoundOnset sound;
    sound.sound = {0.0, azimuth, 0.0, 0.92, -6.0};
    sound.world_azimuth_deg = azimuth;
    publish(id, sound);
    payload::MotionPlanned motion;
    motion.fear_class = "protect_head";
    motion.seed = seed;
    motion.joints.joint_names = {"LShoulderPitch", "RShoulderPitch"};
    motion.joints.times_s = {0.0, 0.5};
    motion.joints.angles = {{1.4, 1.4}, {0.2, 0.3}};
    publish(id, motion);
    if (!step()) return finish(false);
    for (int v = 0; v < 3; ++v) {
      const double yaw = azimuth + 15.0 * (v - 1);
      payload::Frame frame;
      frame.view = v;
      frame.head_yaw_deg = yaw;
      frame.view_azimuth_deg = yaw;
      frame.width = 64;
      frame.height = 48;
      publish(id, frame, make_jpeg(64, 48, v));
      payload::Detections d;
      d.view = v;
      d.width = 64;
      d.height = 48;
      d.boxes.push_back({pipeline::DetectedObject{"dog", "dog", 0.8f, cv::Rect2f(10, 8, 20, 16)}, yaw, 0.0});
      publish(id, d);
      if (!step()) return finish(false);
    }
    publish(id, payload::SoundClasses{{"dog_bark", "siren"}, {0.9f, 0.1f}, 0.0, 3.5, 40.0, false, 1, ""});
    fusion::PairScore pair;
    pair.sound = "dog_bark";
    pair.object = pair.instance = "dog";
    pair.score = 0.6;
    publish(id, payload::Scores{{pair}, 0.05});
    payload::Verdict v;
    v.verdict.in_view = verdict != "not in view";
    if (v.verdict.in_view) v.verdict.object = v.verdict.instance = verdict;
    v.sentence = sentence(verdict);
    publish(id, v);
    if (!step()) return finish(false);
    publish(id, payload::Speech{sentence(verdict), "", 1.0});
    payload::Timings timings;
    timings.timings.onset_to_first_command_ms = 7.5;
    timings.timings.classification_ms = 40.0;
    publish(id, timings);
    finish(true);
  }

  static std::string sentence(const std::string& verdict) {
    return verdict == "not in view" ? "I can't see what made that sound." : "I think it was the " + verdict + ".";
  }

  pipeline::EventBus& bus_;
  std::chrono::milliseconds step_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool armed_ = false, running_ = false;
  std::string trial_, stop_reason_;
  server::FearClassMode mode_;
  double sensitivity_ = 0.5;
  int counter_ = 0;
  std::atomic<int> started_count_{0};
  std::size_t last_trigger_bytes_ = 0;
  std::thread worker_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace startle::test
