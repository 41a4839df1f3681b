// A drawing of NAO's arms for the video (SimRobot has no body camera): forward kinematics of the
// measured joint angles, seen from the front (robot's left on the viewer's right) and the side.
#pragma once
#include <map>
#include <opencv2/core.hpp>
#include <string>

#include "core/kinematics/arm_fk.hpp"
#include "core/kinematics/nao_model.hpp"

namespace startle::video {

// One arm's five angles from a joint map (names as NaoModel::arm_joint_names); a joint the map
// lacks takes its value from `missing`.
kinematics::ArmAngles arm_angles_from(kinematics::ArmSide side, const std::map<std::string, double>& angles,
                                      const kinematics::ArmAngles& missing = {});

// Draws into `panel` (any size, BGR); missing joints are taken as 0 rad.
void draw_arm_view(cv::Mat& panel, const kinematics::NaoModel& model, const std::map<std::string, double>& angles);

}  // namespace startle::video
