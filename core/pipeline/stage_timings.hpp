// Stage timings of one trial: the paper's Table 2 as data, measured per trial. Robot-clock
// latencies are from the sound's onset; compute durations are wall-clock.
#pragma once
#include <nlohmann/json.hpp>
#include <vector>

namespace startle::pipeline {

struct StageTimings {
  double onset_to_detection_ms = -1;      // onset -> LoudSound reached the FearModule
  double onset_to_first_command_ms = -1;  // onset -> head/body turn command sent (Table 2: movement delay)
  double onset_to_arm_command_ms = -1;    // onset -> arm trajectory sent
  double motion_generation_ms = -1;       // MotionGenerator.sample (compute)
  double retarget_ms = -1;                // retargeting + IK (compute)
  double turn_ms = -1;                    // first command -> head/body at the target
  std::vector<double> capture_ms;         // per view: head move to that view + taking the picture (Table 2: taking pictures)
  std::vector<double> detection_ms;       // per view: detector compute (Table 2: YOLO per image)
  double clip_wait_ms = -1;               // onset -> captured clip available
  double classification_ms = -1;         // classifier compute (Table 2: sound classification)
  double scoring_ms = -1;                 // Eq. 2 + verdict
  double onset_to_verdict_ms = -1;        // robot clock, all delays included
  // Compute on the path to the verdict, as if robot and microphones were instantaneous:
  // detection latency + turn planning + detection of every view + classification + scoring.
  double verdict_compute_ms = -1;
  double speech_ms = -1;                  // say() (Table 2 "communication" is the robot-side share)
  double total_ms = -1;                   // onset -> Done/Aborted (robot clock)

  nlohmann::json to_json() const;
};

}  // namespace startle::pipeline
