#include "core/pipeline/live_camera.hpp"

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace startle::pipeline {
using Clock = std::chrono::steady_clock;
constexpr double kDeg = 180.0 / M_PI;

LiveCamera::LiveCamera(std::shared_ptr<robot::Robot> robot, EventBus& bus, double fps, std::function<bool()> wanted,
                       int jpeg_quality)
    : robot_(std::move(robot)), bus_(bus), fps_(fps), wanted_(std::move(wanted)), quality_(jpeg_quality) {
  if (!robot_) throw std::invalid_argument("live camera: no robot");
  if (!(fps > 0 && fps <= 60)) throw std::invalid_argument("live camera: fps must be in (0, 60]");
  if (!wanted_) wanted_ = [] { return true; };
  thread_ = std::thread([this] { loop(); });
}

LiveCamera::~LiveCamera() { stop(); }

void LiveCamera::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool LiveCamera::publish_one() {
  auto img = robot_->live_view();
  if (!img || img->bgr.empty()) return false;
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", img->bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality_});
  payload::Frame f;
  f.view = -1;
  f.live = true;
  f.head_yaw_deg = img->head_yaw_rad * kDeg;
  f.head_pitch_deg = img->head_pitch_rad * kDeg;
  f.body_yaw_deg = img->body_yaw_rad * kDeg;
  f.width = img->bgr.cols;
  f.height = img->bgr.rows;
  f.t_s = img->t_s;
  auto e = make_event("", img->t_s, std::move(f));
  e.jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
  bus_.publish(std::move(e));
  ++published_;
  return true;
}

void LiveCamera::loop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps_));
  auto next = Clock::now();
  bool warned = false;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      if (cv_.wait_until(lock, next, [this] { return stopping_; })) return;
    }
    // Fixed-rate schedule; a tick that ran late does not bunch up the following ones.
    next += period;
    if (next < Clock::now()) next = Clock::now() + period;
    try {
      if (wanted_() && robot_->connected()) publish_one();
      warned = false;
    } catch (const std::exception& e) {
      if (!warned) spdlog::warn("live camera: {}", e.what());
      warned = true;
    }
  }
}

}  // namespace startle::pipeline
