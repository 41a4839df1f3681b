#include "core/kinematics/synthetic_motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/kinematics/frame_mapping.hpp"

namespace startle::kinematics {
namespace {

// Human proportions of the synthetic subject (metres): half shoulder width, shoulder height
// above MediaPipe's hip-centred origin, link lengths.
constexpr double kHalfShoulderWidth = 0.18, kShoulderHeight = 0.48, kUpper = 0.29, kFore = 0.26;

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

Eigen::Vector3d blend(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double w) {
  return ((1 - w) * a.normalized() + w * b.normalized()).normalized();
}

}  // namespace

HumanArmFrame human_frame_from_directions(const Eigen::Vector3d& lu, const Eigen::Vector3d& lf,
                                          const Eigen::Vector3d& ru, const Eigen::Vector3d& rf, double upper_len,
                                          double fore_len, double body_yaw) {
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(body_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto mp = [&](const Eigen::Vector3d& torso) { return torso_to_mediapipe(turn * torso); };
  HumanArmFrame f;
  const Eigen::Vector3d ls(0, kHalfShoulderWidth, kShoulderHeight), rs(0, -kHalfShoulderWidth, kShoulderHeight);
  f.l_shoulder = mp(ls);
  f.l_elbow = mp(ls + upper_len * lu.normalized());
  f.l_wrist = mp(ls + upper_len * lu.normalized() + fore_len * lf.normalized());
  f.r_shoulder = mp(rs);
  f.r_elbow = mp(rs + upper_len * ru.normalized());
  f.r_wrist = mp(rs + upper_len * ru.normalized() + fore_len * rf.normalized());
  return f;
}

std::vector<HumanArmFrame> synthetic_startle_motion(double duration_s, double fps, std::uint64_t seed,
                                                    double jitter_m) {
  if (!(duration_s > 0 && duration_s < 3600 && fps > 0 && fps <= 1000))
    throw std::invalid_argument("synthetic_startle_motion: duration or fps out of range");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, jitter_m);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  // Torso-frame link directions of the left arm (the right one mirrors y).
  const Eigen::Vector3d rest_u(0.05, 0.12, -1), rest_f(0.35, 0.0, -1);
  const Eigen::Vector3d guard_u(0.75 + 0.1 * uni(rng), 0.45, 0.05 + 0.1 * uni(rng)), guard_f(0.15, -0.55, 0.8);
  const double t_raise = 0.4 + 0.1 * std::abs(uni(rng)), raise = 0.35, t_lower = 0.6 * duration_s, lower = 1.2;
  const double tremor_hz = 3 + uni(rng), tremor = 0.06;
  const auto n = static_cast<std::size_t>(std::floor(duration_s * fps)) + 1;
  std::vector<HumanArmFrame> frames;
  frames.reserve(n);
  auto mirror = [](Eigen::Vector3d v) { v.y() = -v.y(); return v; };
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fps;
    std::array<Eigen::Vector3d, 4> dirs;
    for (int side = 0; side < 2; ++side) {
      const double delay = side == 0 ? 0.0 : 0.05;  // the arms are not perfectly in step
      const double w = smoothstep((t - t_raise - delay) / raise) * (1 - smoothstep((t - t_lower - delay) / lower));
      const double shake = tremor * w * std::sin(2 * std::numbers::pi * tremor_hz * t + side);
      Eigen::Vector3d u = blend(rest_u, guard_u, w), f = blend(rest_f, guard_f, w);
      u.z() += shake, f.x() += shake;
      dirs[2 * side] = side == 0 ? u : mirror(u);
      dirs[2 * side + 1] = side == 0 ? f : mirror(f);
    }
    HumanArmFrame fr = human_frame_from_directions(dirs[0], dirs[1], dirs[2], dirs[3], kUpper, kFore, 0.0);
    for (Eigen::Vector3d* p : {&fr.l_elbow, &fr.l_wrist, &fr.r_elbow, &fr.r_wrist})
      *p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    frames.push_back(fr);
  }
  return frames;
}

ArmAngles random_arm_angles(const NaoModel& model, ArmSide side, std::mt19937_64& rng) {
  ArmAngles q{};
  for (int j = 0; j < kArmJointCount; ++j) {
    const JointInfo& ji = model.arm_joint(side, j);
    q[j] = std::uniform_real_distribution<double>(ji.min_rad, ji.max_rad)(rng);
  }
  return q;
}

}  // namespace startle::kinematics
