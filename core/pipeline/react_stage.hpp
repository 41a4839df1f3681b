// React: the turn toward the sound is the trial's first command; the arms' fear motion is
// sampled, retargeted and played on its own thread (the arms and the head move disjoint joints,
// so neither waits for the other).
#pragma once
#include <functional>
#include <optional>
#include <string>

#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_context.hpp"

namespace startle::pipeline {

struct TurnStarted {
  TurnPlan plan;
  double plan_ms = -1;               // planning compute
  double first_command_rel_s = -1;   // robot time of the turn command after the onset
};

// Plans the turn for the sound's azimuth (trial frame) and sends it at once.
TurnStarted start_turn(const TurnPlannerPort& planner, const TrialGuard& guard, double world_azimuth_deg);

struct ArmReaction {
  std::string fear_class;
  HumanMotion human;
  robot::JointTrajectory joints;
  double motion_generation_ms = -1, retarget_ms = -1;
  double onset_to_arm_command_ms = -1;
};

struct ArmInputs {
  const MotionPort& motion;
  const RetargetPort& retarget;
  std::uint64_t seed = 0;
  // Picks the fear class; may wait (per-sound classes wait for the sound's class). nullopt: the
  // trial ended before it could choose.
  std::function<std::optional<std::string>()> choose_class;
  std::function<void(const ArmReaction&)> on_played;  // right after the trajectory was sent
};

// Runs on the trial's arm thread; nullopt when the trial was aborted before the arms moved.
std::optional<ArmReaction> react_with_arms(const ArmInputs& in, const TrialGuard& guard);

}  // namespace startle::pipeline
