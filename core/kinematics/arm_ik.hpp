// Inverse kinematics of one NAO arm for direction targets: the joints whose upper-arm and
// forearm directions best match the retargeted vectors. Analytic when the target is inside the
// limits, projected damped least squares (Levenberg–Marquardt) on the closest reachable
// configuration otherwise. Limits are hard.
// Singular set: ElbowRoll = 0 (ElbowYaw undefined) and ShoulderRoll ± atan(ElbowOffsetY /
// UpperArmLength) = ±90° (ShoulderPitch undefined); both lie outside NAO's limits, but targets
// near them are handled with continuity (see IkParams::elbow_singular_band_rad).
#pragma once

#include <Eigen/Core>

#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

struct IkParams {
  int max_iterations = 60;            // of the damped least-squares fallback
  double initial_damping = 1e-3;      // Levenberg–Marquardt λ, relative to the Gauss-Newton matrix
  double gradient_tolerance = 1e-14;  // stop when the projected gradient is this small
  // Near a straight elbow, ElbowYaw is undefined; within this ElbowRoll band it is blended
  // towards the previous frame's value (weight (sin|ElbowRoll| / sin band)²) to stay continuous.
  double elbow_singular_band_rad = 0.14;
  double wrist_yaw_rad = 0;           // WristYaw is not observable from shoulder/elbow/wrist
};

struct ArmTarget {
  Eigen::Vector3d upper_dir;  // unit, shoulder → elbow, torso frame
  Eigen::Vector3d fore_dir;   // unit, elbow → wrist
};

struct ArmIkResult {
  ArmAngles q{};
  double upper_error_rad = 0;  // angle between achieved and target upper-arm direction
  double fore_error_rad = 0;
  bool reachable = false;      // the exact analytic solution lies inside the limits
  bool used_fallback = false;  // damped least squares was needed
  double max_error_rad() const { return upper_error_rad > fore_error_rad ? upper_error_rad : fore_error_rad; }
};

// The exact solution ignoring limits (ElbowYaw and ShoulderPitch take `previous` or 0 where they
// are undefined). Exposed for tests and for classifying targets.
ArmAngles analytic_arm_ik(const NaoModel& model, ArmSide side, const ArmTarget& target, const ArmAngles* previous,
                          const IkParams& params);

// `previous` (the last frame's solution, may be null) keeps singular joints continuous and
// seeds the fallback. Targets are normalised here; zero or non-finite targets throw.
ArmIkResult solve_arm_ik(const NaoModel& model, ArmSide side, const ArmTarget& target, const IkParams& params,
                         const ArmAngles* previous = nullptr);

// Achieved upper-arm/forearm directions of a configuration.
ArmTarget arm_directions(const NaoModel& model, ArmSide side, const ArmAngles& q);

// Angle between two vectors, accurate for small angles.
double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

bool within_limits(const NaoModel& model, ArmSide side, const ArmAngles& q, double tol = 0);

}  // namespace startle::kinematics
