// The measurements behind `startle eval ik`: FK against nao.md's fixture points, IK∘FK round
// trips over random in-limit configurations, and retargeting of random human arm poses
// (reachable and impossible ones) checked for limits, self-collisions and direction error.
#pragma once

#include <cstdint>

#include "core/kinematics/arm_retargeter.hpp"
#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

// Zero-pose left-arm points in the torso frame, mm (nao.md §1.3, checked there against the URDF).
struct FkFixture {
  const char* point;
  double x_mm, y_mm, z_mm;
};
inline constexpr FkFixture kLeftArmZeroPoseFixtures[] = {
    {"elbow", 105.0, 113.0, 100.0}, {"wrist", 160.95, 113.0, 100.0}, {"hand", 218.7, 113.0, 87.69}};

struct IkEvaluation {
  double fk_fixture_max_err_mm = 0;       // both arms (the right one mirrored in y)
  double roundtrip_max_dir_err_deg = 0;   // n configurations per arm
  double roundtrip_max_joint_err_rad = 0; // ShoulderPitch/Roll, ElbowYaw/Roll (WristYaw is unobservable)
  std::size_t limit_violations = 0;       // retargeted human poses with any joint outside its limits
  std::size_t self_collisions = 0;        // retargeted human poses still in collision
  std::size_t reachable = 0, unreachable = 0;
  double reachable_max_dir_err_deg = 0;
  double unreachable_max_dir_err_deg = 0;   // reported, not bounded: limits/collisions win
  double unreachable_mean_dir_err_deg = 0;
};

// Half of the n human poses are FK images of random in-limit configurations (with random human
// link lengths and a random body yaw of ±25°), half have uniformly random link directions.
IkEvaluation evaluate_ik(const NaoModel& model, const RetargetParams& params, std::size_t n, std::uint64_t seed);

}  // namespace startle::kinematics
