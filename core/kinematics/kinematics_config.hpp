// Reads the "kinematics" config section into the plain structs core/kinematics works with
// (the NaoModel from its model file, retargeting, IK, collision and head-turn parameters).
#pragma once

#include "core/config/config_loader.hpp"
#include "core/kinematics/arm_retargeter.hpp"
#include "core/kinematics/head_turn.hpp"
#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

struct KinematicsSettings {
  NaoModel model;
  RetargetParams retarget;
  HeadTurnParams head_turn;
  double control_period_s = 0.02;
};

// Throws config::ConfigError (section/key) or NaoModelError (model file problems).
KinematicsSettings kinematics_settings_from_config(const config::Config& cfg);

}  // namespace startle::kinematics
