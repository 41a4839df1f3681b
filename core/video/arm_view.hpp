// A drawing of NAO's arms for the video (SimRobot has no body camera): forward kinematics of the
// measured joint angles, seen from the front (robot's left on the viewer's right) and the side.
#pragma once
#include <map>
#include <opencv2/core.hpp>
#include <string>

#include "core/kinematics/nao_model.hpp"

namespace startle::video {

// Draws into `panel` (any size, BGR); missing joints are taken as 0 rad.
void draw_arm_view(cv::Mat& panel, const kinematics::NaoModel& model, const std::map<std::string, double>& angles);

}  // namespace startle::video
