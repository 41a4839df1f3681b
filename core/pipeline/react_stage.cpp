#include "core/pipeline/react_stage.hpp"

namespace startle::pipeline {

TurnStarted start_turn(const TurnPlannerPort& planner, const TrialGuard& guard, double world_azimuth_deg) {
  TurnStarted out;
  const auto w = Clock::now();
  out.plan = planner.plan(world_azimuth_deg);
  out.plan_ms = ms_since(w);
  guard.robot().turn(out.plan.target);
  out.first_command_rel_s = guard.rel();
  return out;
}

std::optional<ArmReaction> react_with_arms(const ArmInputs& in, const TrialGuard& guard) {
  const auto fear_class = in.choose_class();
  if (!fear_class || guard.trial().aborted()) return std::nullopt;
  ArmReaction r;
  r.fear_class = *fear_class;
  auto w = Clock::now();
  r.human = in.motion.sample(r.fear_class, in.seed);
  r.motion_generation_ms = ms_since(w);
  w = Clock::now();
  r.joints = in.retarget.retarget(r.human);
  r.retarget_ms = ms_since(w);
  if (guard.trial().aborted()) return std::nullopt;
  guard.robot().play(r.joints);
  r.onset_to_arm_command_ms = guard.rel() * 1000.0;
  if (in.on_played) in.on_played(r);
  return r;
}

}  // namespace startle::pipeline
