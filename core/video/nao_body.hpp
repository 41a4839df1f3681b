// NAO's body as capsules for the stimulus video, posed by measured joint angles: torso, neck and
// head from the model's collision capsules (the head turned by HeadYaw/HeadPitch about the
// neck), eyes and ears so a head turn shows, both arms by forward kinematics of the model's
// link lengths and joint axes with its arm radii, and standing legs (the fear module never
// moves the legs). BodyYaw, when present, turns everything about the vertical axis. Torso
// frame: x forward, y left, z up, metres; the feet stand on z = kNaoFloorZ.
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

#include "core/kinematics/arm_fk.hpp"
#include "core/kinematics/nao_model.hpp"
#include "core/video/capsule_raster.hpp"

namespace startle::video {

// HipOffsetZ + ThighLength + TibiaLength + FootHeight of NAO H25 (85 + 100 + 102.9 + 45.19 mm).
inline constexpr double kNaoFloorZ = -0.33309;

// Arm joints a trial did not record stay in NAO's rest posture (arms hanging, elbows bent).
kinematics::ArmAngles nao_rest_arm(kinematics::ArmSide side);

struct NaoBody {
  std::vector<Capsule> capsules;
  // Where the posed chain points ended up (world frame), for tests and camera framing.
  std::array<kinematics::ArmPoints, 2> arms;
  Eigen::Vector3d head_centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d gaze = Eigen::Vector3d::UnitX();  // unit, the way the face points
};

NaoBody pose_nao_body(const kinematics::NaoModel& model, const std::map<std::string, double>& angles);

}  // namespace startle::video
