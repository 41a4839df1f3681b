// One frame of human arm landmarks (both shoulders, elbows, wrists) in the MediaPipe Pose
// world-landmark convention: metres, x to the image's right, y down, z away from the camera.
#pragma once
#include <Eigen/Core>

namespace startle::kinematics {

// Subject's left = MediaPipe landmarks 11/13/15, right = 12/14/16.
struct HumanArmFrame {
  Eigen::Vector3d l_shoulder, l_elbow, l_wrist, r_shoulder, r_elbow, r_wrist;
};

}  // namespace startle::kinematics
