// ArmRetargeter: human arm landmark sequences (MediaPipe world frame) → NAO arm joint
// trajectories: frame mapping, Eq. 1, IK with hard limits, self-collision push-out, smoothing,
// resampling to the control period and velocity-limit time scaling.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "core/kinematics/arm_ik.hpp"
#include "core/kinematics/frame_mapping.hpp"
#include "core/kinematics/human_arm_frame.hpp"
#include "core/kinematics/nao_model.hpp"
#include "core/kinematics/self_collision.hpp"
#include "core/kinematics/timed_trajectory.hpp"

namespace startle::kinematics {

struct RetargetParams {
  IkParams ik;
  CollisionParams collision;
  int smoothing_window = 3;        // frames of the source motion (odd; 1 = off)
  double velocity_fraction = 0.9;  // time scaling aims at this fraction of each joint's max velocity
  bool align_to_shoulders = true;  // turn the subject's mean shoulder line onto the torso's y axis
};

// One frame solved: the pose, and how well each arm's directions were met.
struct FrameSolution {
  ArmsPose pose;
  std::array<ArmTarget, 2> targets;          // Eq. 1 directions, [left, right]
  std::array<double, 2> error_rad{};         // max(upper, forearm) direction error of the final pose
  std::array<bool, 2> ik_reachable{};        // exact analytic solution inside the limits
  bool collision_adjusted = false;
  bool reachable() const { return ik_reachable[0] && ik_reachable[1] && !collision_adjusted; }
  double max_error_rad() const { return error_rad[0] > error_rad[1] ? error_rad[0] : error_rad[1]; }
};

struct RetargetReport {
  std::size_t frames = 0;
  std::size_t unreachable_frames = 0;        // a limit or a collision kept the directions from being met
  std::size_t collision_adjusted_frames = 0; // source frames plus resampled frames pushed out of collision
  double max_error_rad = 0;                  // over source frames
  double slowdown = 1.0;
};

class ArmRetargeter {
 public:
  explicit ArmRetargeter(const NaoModel& model, RetargetParams params = {});

  // `frames` at `fps`, output on a `control_period_s` grid. Throws std::invalid_argument for
  // bad rates, an empty sequence or degenerate landmarks (RetargetInputError names the link).
  TimedTrajectory retarget(const std::vector<HumanArmFrame>& frames, double fps, double control_period_s) const;
  TimedTrajectory retarget(const std::vector<HumanArmFrame>& frames, double fps, double control_period_s,
                           RetargetReport& report) const;

  // One frame: `alignment` from alignment_for(); `previous` keeps singular joints continuous.
  FrameSolution solve_frame(const HumanArmFrame& frame, const Eigen::Matrix3d& alignment,
                            const ArmsPose* previous = nullptr) const;
  Eigen::Matrix3d alignment_for(const std::vector<HumanArmFrame>& frames) const;

  const NaoModel& model() const { return model_; }
  const RetargetParams& params() const { return params_; }
  static const std::vector<std::string>& joint_names();  // left arm then right arm

 private:
  NaoModel model_;
  RetargetParams params_;
};

}  // namespace startle::kinematics
