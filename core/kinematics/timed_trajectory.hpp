// TimedTrajectory: a joint-space trajectory (names, times, angles) as the robot plays it, with
// resampling to the control period, uniform time scaling to respect velocity limits, smoothing
// and export in ALMotion.angleInterpolation form.
#pragma once

#include <string>
#include <vector>

#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

// ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute=true) arguments.
struct AngleInterpolationCall {
  std::vector<std::string> names;
  std::vector<std::vector<double>> angle_lists;  // [joint][key]
  std::vector<std::vector<double>> time_lists;   // [joint][key], strictly increasing, > 0
};

struct TimedTrajectory {
  std::vector<std::string> joint_names;
  std::vector<double> times_s;               // strictly increasing
  std::vector<std::vector<double>> angles;   // [frame][joint]
  double slowdown = 1.0;                     // how much longer than the source motion it had to become

  std::size_t frame_count() const { return times_s.size(); }
  double duration_s() const { return times_s.empty() ? 0.0 : times_s.back() - times_s.front(); }
  // Throws std::invalid_argument on inconsistent sizes, non-finite values or unsorted times.
  void validate() const;
  // Key times are shifted so the first frame is reached `lead_in_s` after the call; with
  // lead_in_s <= 0 that is one sample interval (use minimum_lead_in_s() when the robot may
  // start far from the first frame).
  AngleInterpolationCall to_angle_interpolation(double lead_in_s = 0) const;
};

// Linear resampling onto t0, t0+period, … up to and including the last time (the last frame is
// kept exactly; a final interval shorter than the period is allowed).
TimedTrajectory resample(const TimedTrajectory& trajectory, double period_s);

// Zero-phase centred moving average over `window` frames (odd; shrinks symmetrically at the
// ends, so the first and last frames are unchanged). Averages stay inside convex limits.
TimedTrajectory smooth(const TimedTrajectory& trajectory, int window);

// Multiplies all times (relative to the first) by factor >= 1 and multiplies `slowdown` by it.
TimedTrajectory scale_time(const TimedTrajectory& trajectory, double factor);

// Stretches only the intervals where some joint would move faster than `fraction` of its limit,
// each just enough (joint path unchanged, every other interval keeps its pace). One fast moment
// (an ElbowYaw swing near a straight elbow) no longer slows the whole motion the way uniform
// scaling does. `slowdown` is multiplied by the new duration over the old one.
TimedTrajectory stretch_fast_intervals(const TimedTrajectory& trajectory, const std::vector<double>& max_velocity_rad_s,
                                       double fraction);

// max over frames and joints of |Δangle| / (Δt · limit); > 1 means a limit is exceeded.
double velocity_ratio(const TimedTrajectory& trajectory, const std::vector<double>& max_velocity_rad_s);
std::vector<double> max_velocities(const NaoModel& model, const std::vector<std::string>& joint_names);

// Shortest time to reach the first frame from `current` (same joint order) at full velocity.
double minimum_lead_in_s(const TimedTrajectory& trajectory, const std::vector<double>& current,
                         const std::vector<double>& max_velocity_rad_s);

}  // namespace startle::kinematics
