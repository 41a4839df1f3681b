// Look: after the turn, the head visits the three planned views (θ, θ−15°, θ+15°); each picture
// goes to the detector at once, so detection runs while the head moves on. Then each view's
// detections get their bearings in the trial frame (core/vision).
#pragma once
#include <functional>
#include <future>
#include <vector>

#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_context.hpp"
#include "core/pipeline/trial_record.hpp"

namespace startle::pipeline {

class LookStage {
 public:
  LookStage(const ObjectDetectorPort& detector, const TrialGuard& guard) : detector_(detector), guard_(guard) {}
  LookStage(const LookStage&) = delete;
  LookStage& operator=(const LookStage&) = delete;
  ~LookStage();  // waits for detections still running (they use this stage's buffers)

  // Turns to each view, captures it (on_frame: the view with its JPEG) and queues it for detection.
  void capture(const TurnPlan& plan, double turn_timeout_s, const std::function<void(const ViewRecord&)>& on_frame);
  // Waits for each view's detections in order (on_detected after each); checks the trial meanwhile.
  void collect(const std::function<void(const ViewRecord&, double detection_ms)>& on_detected);

  std::vector<ViewRecord>& views() { return views_; }
  const std::vector<double>& capture_ms() const { return capture_ms_; }
  const std::vector<double>& detection_ms() const { return detection_ms_; }

 private:
  const ObjectDetectorPort& detector_;
  const TrialGuard& guard_;
  std::vector<ViewRecord> views_;
  std::vector<double> capture_ms_, detection_ms_;
  std::vector<double> compute_ms_ = std::vector<double>(3, -1);  // written by the detection jobs
  std::shared_future<void> previous_;  // the last view's detection job: they run one at a time
  std::vector<std::future<std::vector<DetectedObject>>> jobs_;
};

// Bearings (trial frame, degrees) of a view's detections: camera direction at capture
// (body + head yaw) plus each box centre's bearing through the pinhole model.
std::vector<double> detection_bearings_deg(const ViewRecord& view);

}  // namespace startle::pipeline
