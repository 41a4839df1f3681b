// Everything about one trial needed to replay and analyse it: the onset, the clip, class
// probabilities, the motion (human and joint space, seed), the three views with their head poses
// and detections, every Eq. 2 pair score, the verdict, the speech and the stage timings.
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/fusion/source_scorer.hpp"
#include "core/pipeline/ports.hpp"
#include "core/pipeline/stage_timings.hpp"

namespace startle::pipeline {

struct ViewRecord {
  int index = 0;                 // 0: θ, 1: θ-15°, 2: θ+15°
  double view_azimuth_deg = 0;   // planned direction (trial frame)
  double head_yaw_rad = 0, head_pitch_rad = 0, body_yaw_rad = 0;  // measured when captured
  double t_s = 0;                // robot clock of the capture
  double hfov_deg = 60.9, vfov_deg = 47.6;
  int width = 0, height = 0;
  std::shared_ptr<const std::vector<std::uint8_t>> jpeg;
  std::vector<DetectedObject> detections;
  std::vector<double> bearings_deg;  // per detection, trial frame
};

struct TrialRecord {
  std::string id;
  std::string scenario;             // empty for a sound from the room or a manual trigger
  std::string source;               // "scenario" | "trigger" | "room"
  std::uint64_t seed = 0;
  std::string state;                // "done" | "aborted"
  std::string abort_reason;         // when aborted
  std::string abort_stage;

  LoudSound onset;
  double onset_head_yaw_rad = 0, onset_body_yaw_rad = 0;
  double world_azimuth_deg = 0;     // the sound's azimuth in the trial frame (after any re-aim)
  // The LoudSound's azimuth (trial frame), when the hearing's refined direction differed by more
  // than kinematics.head_turn.reaim_min_deg and the turn was re-aimed to world_azimuth_deg.
  std::optional<double> reaimed_from_deg;
  std::optional<double> true_azimuth_deg;  // ground truth (simulation)

  std::optional<audio::AudioClip> clip;
  double clip_start_s = 0;
  std::vector<std::string> class_names;
  std::vector<float> class_probabilities;
  bool early_decision = false;      // the classes come from the early clip (the hearing's first second)

  std::string fear_class;
  std::optional<HumanMotion> human_motion;
  std::optional<robot::JointTrajectory> joint_motion;
  std::vector<double> executed_times_s;  // when the robot reached each key (may lag the plan)

  TurnPlan turn_plan;
  std::vector<ViewRecord> views;
  std::vector<fusion::ObjectObservation> observations;  // after merging the views
  std::vector<fusion::PairScore> pairs;
  std::optional<fusion::Verdict> verdict;
  std::string sentence;
  std::optional<robot::Speech> speech;
  std::string expected_verdict;     // scenarios only

  StageTimings timings;

  // Sorted (class, probability) pairs, most likely first.
  std::vector<std::pair<std::string, double>> ranked_classes() const;
  // The record as JSON (images and audio referenced by metadata only).
  nlohmann::json to_json() const;
};

nlohmann::json to_json(const HumanMotion& m);
nlohmann::json to_json(const robot::JointTrajectory& t);
nlohmann::json to_json(const DetectedObject& d);

}  // namespace startle::pipeline
