#include "core/kinematics/ik_evaluation.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include "core/kinematics/arm_fk.hpp"
#include "core/kinematics/synthetic_motion.hpp"

namespace startle::kinematics {
namespace {

constexpr double kRadToDeg = 180 / std::numbers::pi;

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Eigen::Vector3d v;
  do v = Eigen::Vector3d(g(rng), g(rng), g(rng));
  while (v.norm() < 1e-6);
  return v.normalized();
}

}  // namespace

IkEvaluation evaluate_ik(const NaoModel& model, const RetargetParams& params, std::size_t n, std::uint64_t seed) {
  IkEvaluation ev;
  for (ArmSide s : kArmSides) {
    const ArmPoints p = forward_kinematics(model, s, ArmAngles{});
    const Eigen::Vector3d pts[] = {p.elbow, p.wrist, p.hand};
    for (int i = 0; i < 3; ++i) {
      const auto& fx = kLeftArmZeroPoseFixtures[i];
      const Eigen::Vector3d want(fx.x_mm, NaoModel::side_sign(s) * fx.y_mm, fx.z_mm);
      ev.fk_fixture_max_err_mm = std::max(ev.fk_fixture_max_err_mm, (pts[i] * 1e3 - want).norm());
    }
  }

  std::mt19937_64 rng(seed);
  for (std::size_t k = 0; k < n; ++k) {
    for (ArmSide s : kArmSides) {
      ArmAngles q = random_arm_angles(model, s, rng);
      const ArmIkResult r = solve_arm_ik(model, s, arm_directions(model, s, q), params.ik);
      ev.roundtrip_max_dir_err_deg = std::max(ev.roundtrip_max_dir_err_deg, r.max_error_rad() * kRadToDeg);
      for (int j = 0; j < kWristYaw; ++j)
        ev.roundtrip_max_joint_err_rad = std::max(ev.roundtrip_max_joint_err_rad, std::abs(r.q[j] - q[j]));
    }
  }

  const ArmRetargeter retargeter(model, params);
  std::uniform_real_distribution<double> upper_len(0.22, 0.34), fore_len(0.20, 0.30), yaw(-0.44, 0.44);
  double unreachable_sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    std::array<Eigen::Vector3d, 4> d;
    if (k % 2 == 0) {
      for (ArmSide s : kArmSides) {
        const ArmTarget t = arm_directions(model, s, random_arm_angles(model, s, rng));
        d[2 * static_cast<int>(s)] = t.upper_dir, d[2 * static_cast<int>(s) + 1] = t.fore_dir;
      }
    } else {
      for (auto& v : d) v = random_unit(rng);
    }
    const HumanArmFrame frame =
        human_frame_from_directions(d[0], d[1], d[2], d[3], upper_len(rng), fore_len(rng), yaw(rng));
    const FrameSolution sol = retargeter.solve_frame(frame, retargeter.alignment_for({frame}));
    bool violated = false;
    for (ArmSide s : kArmSides)
      if (!within_limits(model, s, sol.pose.arm(s))) violated = true;
    if (violated) ++ev.limit_violations;
    if (in_self_collision(model, sol.pose)) ++ev.self_collisions;
    const double err = sol.max_error_rad() * kRadToDeg;
    if (sol.reachable()) {
      ++ev.reachable;
      ev.reachable_max_dir_err_deg = std::max(ev.reachable_max_dir_err_deg, err);
    } else {
      ++ev.unreachable;
      ev.unreachable_max_dir_err_deg = std::max(ev.unreachable_max_dir_err_deg, err);
      unreachable_sum += err;
    }
  }
  if (ev.unreachable) ev.unreachable_mean_dir_err_deg = unreachable_sum / static_cast<double>(ev.unreachable);
  return ev;
}

}  // namespace startle::kinematics
