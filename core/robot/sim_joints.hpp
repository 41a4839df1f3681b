// SimRobot's joints: each joint follows piecewise-linear segments that never exceed NAO's
// velocity limit, so a commanded trajectory is executed late (not faster) when it is too fast.
#pragma once
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "core/robot/robot.hpp"

namespace startle::robot {

struct JointSpec {
  double max_velocity_rad_s = 8.26797;
  double min_rad = -2.0857, max_rad = 2.0857;
  double initial_rad = 0;
};

// NAO V5 head, arm and (virtual) body-yaw joints: velocity and position limits from nao.md
// (URDF no-load velocities; BodyYaw is the whole-body turn, taken as 1 rad/s for walking in place).
std::map<std::string, JointSpec> nao_joint_specs();

class SimJoints {
 public:
  explicit SimJoints(std::map<std::string, JointSpec> specs);

  // Straight to `target` at full speed, starting at `now` (+ `delay`).
  void move_to(const std::string& joint, double target_rad, double now, double delay = 0);
  // Tracks the trajectory's keys (times relative to now + delay); a key that cannot be reached at
  // the velocity limit is reached as soon as possible instead. Returns the executed key times.
  std::vector<double> follow(const JointTrajectory& trajectory, double now, double delay = 0);
  // Freezes every joint where it is at `now`.
  void halt(double now);
  // Every joint back at its initial angle from `now` on (between trials).
  void reset(double now);

  double angle(const std::string& joint, double t) const;
  std::map<std::string, double> angles(double t) const;
  // When the last of these joints stops moving (for all joints when `joints` is empty).
  double busy_until(const std::vector<std::string>& joints) const;
  bool has(const std::string& joint) const { return specs_.count(joint) > 0; }
  const std::map<std::string, JointSpec>& specs() const { return specs_; }

 private:
  struct Point { double t, a; };
  double angle_locked(const std::string& joint, double t) const;
  const JointSpec& spec(const std::string& joint) const;
  std::map<std::string, JointSpec> specs_;
  std::map<std::string, std::vector<Point>> path_;  // non-decreasing t; constant after the last point
  mutable std::mutex mutex_;
};

}  // namespace startle::robot
