#include "models/motion/arm_features.hpp"

namespace startle::motion {

Eigen::Matrix<double, kCoordCount, 1> arm_coords(const kinematics::HumanArmFrame& f) {
  Eigen::Matrix<double, kCoordCount, 1> v;
  v << f.l_elbow - f.l_shoulder, f.l_wrist - f.l_shoulder, f.r_elbow - f.r_shoulder, f.r_wrist - f.r_shoulder;
  return v;
}

Eigen::MatrixXd sequence_coords(const std::vector<kinematics::HumanArmFrame>& frames) {
  Eigen::MatrixXd m(kCoordCount, static_cast<Eigen::Index>(frames.size()));
  for (std::size_t i = 0; i < frames.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = arm_coords(frames[i]);
  return m;
}

Eigen::MatrixXd sequence_features(const std::vector<kinematics::HumanArmFrame>& frames) {
  const auto n = static_cast<Eigen::Index>(frames.size());
  Eigen::MatrixXd m(kFeatureCount, n);
  m.topRows(kCoordCount) = sequence_coords(frames);
  for (Eigen::Index i = 0; i < n; ++i) m(kProgressRow, i) = n > 1 ? double(i) / double(n - 1) : 1.0;
  return m;
}

std::vector<kinematics::HumanArmFrame> frames_from_coords(const Eigen::MatrixXd& coords,
                                                          const Eigen::Vector3d& l_shoulder,
                                                          const Eigen::Vector3d& r_shoulder) {
  std::vector<kinematics::HumanArmFrame> frames(static_cast<std::size_t>(coords.cols()));
  for (Eigen::Index i = 0; i < coords.cols(); ++i) {
    auto& f = frames[static_cast<std::size_t>(i)];
    f.l_shoulder = l_shoulder;
    f.r_shoulder = r_shoulder;
    f.l_elbow = l_shoulder + coords.col(i).segment<3>(0);
    f.l_wrist = l_shoulder + coords.col(i).segment<3>(3);
    f.r_elbow = r_shoulder + coords.col(i).segment<3>(6);
    f.r_wrist = r_shoulder + coords.col(i).segment<3>(9);
  }
  return frames;
}

}  // namespace startle::motion
