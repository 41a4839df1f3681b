// One frame of human arm landmarks (shoulder, elbow, wrist of both arms) as produced by
// MediaPipe world landmarks; the input of arm retargeting.
#pragma once

#include <Eigen/Core>

namespace startle::kinematics {

// MediaPipe world-landmark convention: metres, x to the image's right, y down, z away from the
// camera. "l_" is the subject's left arm (MediaPipe landmarks 11/13/15), "r_" the subject's
// right arm (12/14/16).
struct HumanArmFrame {
  Eigen::Vector3d l_shoulder, l_elbow, l_wrist, r_shoulder, r_elbow, r_wrist;
};

}  // namespace startle::kinematics
