#include "core/robot/sim_joints.hpp"

#include <algorithm>
#include <cmath>

namespace startle::robot {

std::map<std::string, JointSpec> nao_joint_specs() {
  const double v_fast = 8.26797, v_slow = 7.19407, v_wrist = 24.6229;
  std::map<std::string, JointSpec> s;
  s["HeadYaw"] = {v_fast, -2.0857, 2.0857, 0};
  s["HeadPitch"] = {v_slow, -0.6720, 0.5149, 0};
  for (const std::string side : {"L", "R"}) {
    const double sign = side == "L" ? 1 : -1;
    s[side + "ShoulderPitch"] = {v_fast, -2.0857, 2.0857, 1.4};
    s[side + "ShoulderRoll"] = side == "L" ? JointSpec{v_slow, -0.3142, 1.3265, 0.2} : JointSpec{v_slow, -1.3265, 0.3142, -0.2};
    s[side + "ElbowYaw"] = {v_fast, -2.0857, 2.0857, -1.2 * sign};
    s[side + "ElbowRoll"] = side == "L" ? JointSpec{v_slow, -1.5446, -0.0349, -0.5} : JointSpec{v_slow, 0.0349, 1.5446, 0.5};
    s[side + "WristYaw"] = {v_wrist, -1.8238, 1.8238, 0};
  }
  s["BodyYaw"] = {1.0, -M_PI, M_PI, 0};
  return s;
}

SimJoints::SimJoints(std::map<std::string, JointSpec> specs) : specs_(std::move(specs)) {
  for (const auto& [name, sp] : specs_) path_[name] = {{0.0, std::clamp(sp.initial_rad, sp.min_rad, sp.max_rad)}};
}

const JointSpec& SimJoints::spec(const std::string& joint) const {
  const auto it = specs_.find(joint);
  if (it == specs_.end()) throw RobotError("unknown joint \"" + joint + "\"");
  return it->second;
}

double SimJoints::angle_locked(const std::string& joint, double t) const {
  const auto& p = path_.at(joint);
  if (t <= p.front().t) return p.front().a;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (t < p[i].t) {
      const double span = p[i].t - p[i - 1].t;
      const double u = span > 0 ? (t - p[i - 1].t) / span : 1.0;
      return p[i - 1].a + u * (p[i].a - p[i - 1].a);
    }
  }
  return p.back().a;
}

void SimJoints::move_to(const std::string& joint, double target_rad, double now, double delay) {
  const auto& sp = spec(joint);
  std::lock_guard lock(mutex_);
  const double a0 = angle_locked(joint, now);
  const double target = std::clamp(target_rad, sp.min_rad, sp.max_rad);
  const double t1 = now + std::max(0.0, delay);
  path_[joint] = {{now, a0}, {t1, a0}, {t1 + std::fabs(target - a0) / sp.max_velocity_rad_s, target}};
}

std::vector<double> SimJoints::follow(const JointTrajectory& trajectory, double now, double delay) {
  trajectory.validate();
  for (const auto& j : trajectory.joint_names) spec(j);
  std::lock_guard lock(mutex_);
  const double t_start = now + std::max(0.0, delay);
  std::vector<double> executed(trajectory.times_s.size(), t_start);
  for (std::size_t j = 0; j < trajectory.joint_names.size(); ++j) {
    const auto& name = trajectory.joint_names[j];
    const auto& sp = specs_.at(name);
    const double a0 = angle_locked(name, now);
    std::vector<Point> p{{now, a0}, {t_start, a0}};
    for (std::size_t k = 0; k < trajectory.times_s.size(); ++k) {
      const double target = std::clamp(trajectory.angles[k][j], sp.min_rad, sp.max_rad);
      const double earliest = p.back().t + std::fabs(target - p.back().a) / sp.max_velocity_rad_s;
      p.push_back({std::max(t_start + trajectory.times_s[k], earliest), target});
    }
    path_[name] = std::move(p);
  }
  // A key counts as executed when every joint has reached it; one joint's delay shifts the key.
  for (std::size_t k = 0; k < trajectory.times_s.size(); ++k)
    for (const auto& name : trajectory.joint_names) executed[k] = std::max(executed[k], path_.at(name)[k + 2].t);
  for (auto& t : executed) t -= now;
  return executed;
}

void SimJoints::halt(double now) {
  std::lock_guard lock(mutex_);
  for (auto& [name, p] : path_) p = {{now, angle_locked(name, now)}};
}

void SimJoints::reset(double now) {
  std::lock_guard lock(mutex_);
  for (auto& [name, p] : path_) {
    const auto& sp = specs_.at(name);
    p = {{now, std::clamp(sp.initial_rad, sp.min_rad, sp.max_rad)}};
  }
}

double SimJoints::angle(const std::string& joint, double t) const {
  spec(joint);
  std::lock_guard lock(mutex_);
  return angle_locked(joint, t);
}

std::map<std::string, double> SimJoints::angles(double t) const {
  std::lock_guard lock(mutex_);
  std::map<std::string, double> out;
  for (const auto& [name, p] : path_) out[name] = angle_locked(name, t);
  return out;
}

double SimJoints::busy_until(const std::vector<std::string>& joints) const {
  std::lock_guard lock(mutex_);
  double t = 0;
  if (joints.empty()) {
    for (const auto& [name, p] : path_) t = std::max(t, p.back().t);
  } else {
    for (const auto& j : joints) {
      const auto it = path_.find(j);
      if (it != path_.end()) t = std::max(t, it->second.back().t);
    }
  }
  return t;
}

}  // namespace startle::robot
