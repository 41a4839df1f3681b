// Synthetic human arm motions in the MediaPipe world frame: a startle-like "hands up to the
// face" sequence for benchmarks and tests, and random arm poses (reachable or not) for the IK
// evaluation. Deterministic for a given seed.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "core/kinematics/human_arm_frame.hpp"
#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

// Arms hanging, a fast raise of both hands in front of the face (~0.35 s), a trembling hold,
// a slow lowering. `jitter_m` adds landmark noise like a pose tracker's.
std::vector<HumanArmFrame> synthetic_startle_motion(double duration_s, double fps, std::uint64_t seed,
                                                    double jitter_m = 0.003);

// A human frame whose link directions (torso frame) are given, with human-like link lengths
// and shoulders; `body_yaw_rad` turns the whole subject about the vertical.
HumanArmFrame human_frame_from_directions(const Eigen::Vector3d& l_upper, const Eigen::Vector3d& l_fore,
                                          const Eigen::Vector3d& r_upper, const Eigen::Vector3d& r_fore,
                                          double upper_len_m, double fore_len_m, double body_yaw_rad);

// Uniform random in-limit arm angles.
ArmAngles random_arm_angles(const NaoModel& model, ArmSide side, std::mt19937_64& rng);

}  // namespace startle::kinematics
