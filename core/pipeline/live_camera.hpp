// The robot's camera as a live stream: while `wanted()` says someone is watching, the current
// view (Robot::live_view()) is published as a JPEG "frame" event outside any trial (view -1)
// every 1/fps seconds. Nobody watching: nothing is rendered or encoded.
#pragma once
#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "core/pipeline/event_bus.hpp"
#include "core/robot/robot.hpp"

namespace startle::pipeline {

class LiveCamera {
 public:
  // Throws std::invalid_argument for fps outside (0, 60] or a missing robot.
  LiveCamera(std::shared_ptr<robot::Robot> robot, EventBus& bus, double fps, std::function<bool()> wanted,
             int jpeg_quality = 75);
  ~LiveCamera();
  LiveCamera(const LiveCamera&) = delete;
  LiveCamera& operator=(const LiveCamera&) = delete;

  void stop();  // idempotent; joins the thread
  std::uint64_t published() const { return published_.load(); }
  double fps() const { return fps_; }

 private:
  void loop();
  bool publish_one();

  std::shared_ptr<robot::Robot> robot_;
  EventBus& bus_;
  double fps_;
  std::function<bool()> wanted_;
  int quality_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::atomic<std::uint64_t> published_{0};
  std::thread thread_;
};

}  // namespace startle::pipeline
