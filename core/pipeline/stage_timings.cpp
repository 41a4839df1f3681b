#include "core/pipeline/stage_timings.hpp"

#include <numeric>

namespace startle::pipeline {

nlohmann::json StageTimings::to_json() const {
  auto sum = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); };
  return {{"onset_to_detection_ms", onset_to_detection_ms},
          {"onset_to_first_command_ms", onset_to_first_command_ms},
          {"onset_to_arm_command_ms", onset_to_arm_command_ms},
          {"motion_generation_ms", motion_generation_ms},
          {"retarget_ms", retarget_ms},
          {"turn_ms", turn_ms},
          {"capture_ms", capture_ms},
          {"capture_total_ms", sum(capture_ms)},
          {"detection_ms", detection_ms},
          {"detection_total_ms", sum(detection_ms)},
          {"clip_wait_ms", clip_wait_ms},
          {"classification_ms", classification_ms},
          {"scoring_ms", scoring_ms},
          {"onset_to_verdict_ms", onset_to_verdict_ms},
          {"verdict_compute_ms", verdict_compute_ms},
          {"speech_ms", speech_ms},
          {"total_ms", total_ms}};
}

}  // namespace startle::pipeline
