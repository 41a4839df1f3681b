// The network's view of a frame: elbows and wrists relative to their own shoulder (12 values,
// shoulders are fixed and not modelled) plus the progress ramp, and back again.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "core/kinematics/human_arm_frame.hpp"

namespace startle::motion {

constexpr int kCoordCount = 12;    // l_elbow, l_wrist, r_elbow, r_wrist (xyz, minus their shoulder)
constexpr int kFeatureCount = 13;  // + progress
constexpr int kProgressRow = 12;

Eigen::Matrix<double, kCoordCount, 1> arm_coords(const kinematics::HumanArmFrame& f);

// kFeatureCount × N: coordinates and the linear progress ramp i/(N−1).
Eigen::MatrixXd sequence_features(const std::vector<kinematics::HumanArmFrame>& frames);

// kCoordCount × N (no progress), for distances between motions.
Eigen::MatrixXd sequence_coords(const std::vector<kinematics::HumanArmFrame>& frames);

// Rebuilds frames from coordinate columns (rows 0..11 used) and fixed shoulder positions.
std::vector<kinematics::HumanArmFrame> frames_from_coords(const Eigen::MatrixXd& coords,
                                                          const Eigen::Vector3d& l_shoulder,
                                                          const Eigen::Vector3d& r_shoulder);

}  // namespace startle::motion
