#include "core/kinematics/kinematics_config.hpp"

#include <numbers>

#include "core/config/config_error.hpp"

namespace startle::kinematics {

KinematicsSettings kinematics_settings_from_config(const config::Config& cfg) {
  constexpr double deg = std::numbers::pi / 180;
  const nlohmann::json& k = cfg.at("kinematics");
  try {
    KinematicsSettings s{load_nao_model(k.at("model_file").get<std::string>()), {}, {}, 0.02};
    s.control_period_s = k.at("control_period_s").get<double>();
    s.retarget.velocity_fraction = k.at("velocity_fraction").get<double>();
    s.retarget.smoothing_window = k.at("smoothing_window").get<int>();
    if (s.retarget.smoothing_window % 2 == 0)
      throw config::ConfigError(cfg.file.string(), "kinematics.smoothing_window", "must be odd");
    s.retarget.align_to_shoulders = k.at("align_to_shoulders").get<bool>();
    const auto& ik = k.at("ik");
    s.retarget.ik.max_iterations = ik.at("max_iterations").get<int>();
    s.retarget.ik.initial_damping = ik.at("initial_damping").get<double>();
    s.retarget.ik.elbow_singular_band_rad = ik.at("elbow_singular_band_deg").get<double>() * deg;
    s.retarget.ik.wrist_yaw_rad = ik.at("wrist_yaw_deg").get<double>() * deg;
    const auto& col = k.at("collision");
    s.retarget.collision.margin_m = col.at("margin_mm").get<double>() * 1e-3;
    s.retarget.collision.max_iterations = col.at("max_iterations").get<int>();
    const auto& ht = k.at("head_turn");
    s.head_turn.capture_offset_deg = ht.at("capture_offset_deg").get<double>();
    s.head_turn.yaw_margin_deg = ht.at("yaw_margin_deg").get<double>();
    s.head_turn.pitch_deg = ht.at("pitch_deg").get<double>();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw config::ConfigError(cfg.file.string(), "kinematics", e.what());
  }
}

}  // namespace startle::kinematics
