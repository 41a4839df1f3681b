#include "core/pipeline/look_stage.hpp"

#include <opencv2/imgcodecs.hpp>

#include "core/vision/bearings.hpp"

namespace startle::pipeline {
namespace {
constexpr double kDeg = 180.0 / M_PI;
}

LookStage::~LookStage() {
  for (auto& j : jobs_)
    if (j.valid()) j.wait();
}

void LookStage::capture(const TurnPlan& plan, double turn_timeout_s, const std::function<void(const ViewRecord&)>& on_frame) {
  auto& robot = guard_.robot();
  for (int v = 0; v < 3; ++v) {
    guard_.check();
    const auto w = Clock::now();
    robot.turn(plan.views[static_cast<std::size_t>(v)]);
    guard_.wait_robot(robot::MotionPart::Turn, turn_timeout_s);
    robot::CameraImage img = robot.capture();
    if (img.bgr.empty()) throw std::runtime_error("camera returned an empty image");
    capture_ms_.push_back(ms_since(w));
    ViewRecord view;
    view.index = v;
    view.view_azimuth_deg = plan.view_azimuths_deg[static_cast<std::size_t>(v)];
    view.head_yaw_rad = img.head_yaw_rad;
    view.head_pitch_rad = img.head_pitch_rad;
    view.body_yaw_rad = img.body_yaw_rad;
    view.t_s = img.t_s;
    view.hfov_deg = img.hfov_deg;
    view.vfov_deg = img.vfov_deg;
    view.width = img.bgr.cols;
    view.height = img.bgr.rows;
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", img.bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, 85});
    view.jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
    on_frame(view);
    views_.push_back(std::move(view));
    // The detector runs one image at a time (one net), so each view's job first waits for the
    // previous view's: its detection time is then the compute alone, not time queued behind it
    // (which only exists because the simulated captures are quicker than detection).
    std::promise<void> this_done;
    auto previous = std::exchange(previous_, this_done.get_future().share());
    jobs_.push_back(std::async(std::launch::async, [this, bgr = img.bgr, v, previous, done = std::move(this_done)]() mutable {
      if (previous.valid()) previous.wait();
      const auto w2 = Clock::now();
      try {
        auto out = detector_.detect(bgr);
        compute_ms_[static_cast<std::size_t>(v)] = ms_since(w2);
        done.set_value();
        return out;
      } catch (...) {
        done.set_value();
        throw;
      }
    }));
  }
}

void LookStage::collect(const std::function<void(const ViewRecord&, double)>& on_detected) {
  for (std::size_t v = 0; v < jobs_.size(); ++v) {
    while (jobs_[v].wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) guard_.check();
    auto& view = views_[v];
    view.detections = jobs_[v].get();
    view.bearings_deg = detection_bearings_deg(view);
    detection_ms_.push_back(compute_ms_[v]);
    on_detected(view, compute_ms_[v]);
  }
}

std::vector<double> detection_bearings_deg(const ViewRecord& view) {
  vision::CameraModel camera{view.hfov_deg, view.vfov_deg, view.width, view.height};
  std::vector<double> out;
  for (const auto& l : vision::locate_detections(view.detections, camera, (view.body_yaw_rad + view.head_yaw_rad) * kDeg, view.index))
    out.push_back(l.azimuth_deg);
  return out;
}

}  // namespace startle::pipeline
