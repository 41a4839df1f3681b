#include "core/kinematics/timed_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace startle::kinematics {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("TimedTrajectory: " + what);
}

}  // namespace

void TimedTrajectory::validate() const {
  require(!joint_names.empty(), "no joints");
  require(angles.size() == times_s.size(), "angles and times_s differ in length");
  for (std::size_t k = 0; k < times_s.size(); ++k) {
    require(std::isfinite(times_s[k]), "non-finite time at frame " + std::to_string(k));
    require(k == 0 || times_s[k] > times_s[k - 1], "times not strictly increasing at frame " + std::to_string(k));
    require(angles[k].size() == joint_names.size(), "frame " + std::to_string(k) + " has the wrong joint count");
    for (double a : angles[k]) require(std::isfinite(a), "non-finite angle at frame " + std::to_string(k));
  }
  require(std::isfinite(slowdown) && slowdown > 0, "slowdown must be positive");
}

AngleInterpolationCall TimedTrajectory::to_angle_interpolation(double lead_in_s) const {
  validate();
  require(!times_s.empty(), "empty trajectory");
  double lead = lead_in_s;
  if (!(lead > 0)) lead = times_s.size() > 1 ? times_s[1] - times_s[0] : 1.0;
  AngleInterpolationCall call;
  call.names = joint_names;
  call.angle_lists.assign(joint_names.size(), {});
  call.time_lists.assign(joint_names.size(), {});
  for (std::size_t j = 0; j < joint_names.size(); ++j) {
    call.angle_lists[j].reserve(times_s.size());
    call.time_lists[j].reserve(times_s.size());
    for (std::size_t k = 0; k < times_s.size(); ++k) {
      call.angle_lists[j].push_back(angles[k][j]);
      call.time_lists[j].push_back(lead + (times_s[k] - times_s.front()));
    }
  }
  return call;
}

TimedTrajectory resample(const TimedTrajectory& in, double period_s) {
  in.validate();
  require(std::isfinite(period_s) && period_s > 0, "resample period must be positive");
  TimedTrajectory out;
  out.joint_names = in.joint_names;
  out.slowdown = in.slowdown;
  if (in.times_s.empty()) return out;
  const double t0 = in.times_s.front(), duration = in.duration_s();
  const double steps = std::floor(duration / period_s + 1e-9);
  require(steps < 1e7, "resampling would create more than 10 million frames");
  const std::size_t n = static_cast<std::size_t>(steps);
  out.times_s.reserve(n + 2);
  out.angles.reserve(n + 2);
  std::size_t seg = 0;
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = t0 + static_cast<double>(k) * period_s;
    while (seg + 1 < in.times_s.size() - 1 && in.times_s[seg + 1] <= t) ++seg;
    std::vector<double> q = in.angles[seg];
    if (seg + 1 < in.times_s.size()) {
      const double w = std::clamp((t - in.times_s[seg]) / (in.times_s[seg + 1] - in.times_s[seg]), 0.0, 1.0);
      for (std::size_t j = 0; j < q.size(); ++j) q[j] += w * (in.angles[seg + 1][j] - in.angles[seg][j]);
    }
    out.times_s.push_back(t);
    out.angles.push_back(std::move(q));
  }
  // Keep the final frame exactly (unless it already landed on the grid).
  if (in.times_s.back() - out.times_s.back() > 1e-9 * std::max(1.0, period_s)) {
    out.times_s.push_back(in.times_s.back());
    out.angles.push_back(in.angles.back());
  } else {
    out.times_s.back() = in.times_s.back();
    out.angles.back() = in.angles.back();
  }
  return out;
}

TimedTrajectory smooth(const TimedTrajectory& in, int window) {
  in.validate();
  require(window >= 1 && window % 2 == 1, "smoothing window must be a positive odd number");
  TimedTrajectory out = in;
  const int n = static_cast<int>(in.times_s.size());
  const int half = window / 2;
  for (int k = 0; k < n; ++k) {
    const int h = std::min({half, k, n - 1 - k});
    for (std::size_t j = 0; j < in.joint_names.size(); ++j) {
      double sum = 0;
      for (int i = k - h; i <= k + h; ++i) sum += in.angles[i][j];
      out.angles[k][j] = sum / (2 * h + 1);
    }
  }
  return out;
}

TimedTrajectory scale_time(const TimedTrajectory& in, double factor) {
  require(std::isfinite(factor) && factor >= 1, "time scale factor must be >= 1");
  TimedTrajectory out = in;
  if (in.times_s.empty()) return out;
  const double t0 = in.times_s.front();
  for (double& t : out.times_s) t = t0 + (t - t0) * factor;
  out.slowdown = in.slowdown * factor;
  return out;
}

TimedTrajectory stretch_fast_intervals(const TimedTrajectory& in, const std::vector<double>& vmax, double fraction) {
  require(vmax.size() == in.joint_names.size(), "velocity limits do not match the joints");
  require(std::isfinite(fraction) && fraction > 0 && fraction <= 1, "velocity fraction must be in (0, 1]");
  TimedTrajectory out = in;
  if (in.times_s.size() < 2) return out;
  double t = in.times_s.front();
  for (std::size_t k = 1; k < in.times_s.size(); ++k) {
    const double dt = in.times_s[k] - in.times_s[k - 1];
    double needed = dt;  // the shortest interval that keeps every joint at or below fraction × limit
    for (std::size_t j = 0; j < vmax.size(); ++j)
      needed = std::max(needed, std::abs(in.angles[k][j] - in.angles[k - 1][j]) / (fraction * vmax[j]));
    t += needed;
    out.times_s[k] = t;
  }
  out.slowdown = in.slowdown * (out.duration_s() / in.duration_s());
  return out;
}

double velocity_ratio(const TimedTrajectory& tr, const std::vector<double>& vmax) {
  require(vmax.size() == tr.joint_names.size(), "velocity limits do not match the joints");
  double worst = 0;
  for (std::size_t k = 1; k < tr.times_s.size(); ++k) {
    const double dt = tr.times_s[k] - tr.times_s[k - 1];
    for (std::size_t j = 0; j < vmax.size(); ++j)
      worst = std::max(worst, std::abs(tr.angles[k][j] - tr.angles[k - 1][j]) / (dt * vmax[j]));
  }
  return worst;
}

std::vector<double> max_velocities(const NaoModel& model, const std::vector<std::string>& names) {
  std::vector<double> v;
  v.reserve(names.size());
  for (const auto& n : names) v.push_back(model.joint(n).max_velocity_rad_s);
  return v;
}

double minimum_lead_in_s(const TimedTrajectory& tr, const std::vector<double>& current, const std::vector<double>& vmax) {
  require(!tr.angles.empty(), "empty trajectory");
  require(current.size() == tr.joint_names.size() && vmax.size() == tr.joint_names.size(),
          "current angles / velocity limits do not match the joints");
  double t = 0;
  for (std::size_t j = 0; j < current.size(); ++j) t = std::max(t, std::abs(tr.angles.front()[j] - current[j]) / vmax[j]);
  return t;
}

}  // namespace startle::kinematics
