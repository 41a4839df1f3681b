#include "core/kinematics/nao_model.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/config/config_error.hpp"
#include "core/config/config_loader.hpp"
#include "core/kinematics/kinematics_config.hpp"
#include "tests/support/test_env.hpp"

namespace fs = std::filesystem;
using namespace startle::kinematics;
using nlohmann::json;

namespace {

json shipped_model_json() {
  std::ifstream in(startle::test::source_dir() / "config" / "nao_v5.json");
  return json::parse(in);
}

void expect_model_error(const json& doc, const std::string& fragment) {
  try {
    nao_model_from_json(doc, "m.json");
    FAIL() << "expected NaoModelError containing '" << fragment << "'";
  } catch (const NaoModelError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("m.json"), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(NaoModel, ShippedFileEqualsBuiltInDefault) {
  const NaoModel file = load_nao_model(startle::test::source_dir() / "config" / "nao_v5.json");
  const NaoModel def = nao_model_default();
  const json a = nao_model_to_json(file.spec()), b = nao_model_to_json(def.spec());
  ASSERT_EQ(a["joints"].size(), b["joints"].size());
  for (const auto& name : NaoModel::joint_names()) {
    EXPECT_DOUBLE_EQ(file.joint(name).min_rad, def.joint(name).min_rad) << name;
    EXPECT_DOUBLE_EQ(file.joint(name).max_rad, def.joint(name).max_rad) << name;
    EXPECT_DOUBLE_EQ(file.joint(name).max_velocity_rad_s, def.joint(name).max_velocity_rad_s) << name;
  }
  for (const auto& [k, v] : b["lengths_mm"].items()) EXPECT_NEAR(a["lengths_mm"][k].get<double>(), v.get<double>(), 1e-9) << k;
  ASSERT_EQ(file.head_pitch_table().size(), def.head_pitch_table().size());
  for (std::size_t i = 0; i < def.head_pitch_table().size(); ++i) {
    EXPECT_DOUBLE_EQ(file.head_pitch_table()[i].yaw_rad, def.head_pitch_table()[i].yaw_rad);
    EXPECT_DOUBLE_EQ(file.head_pitch_table()[i].pitch_min_rad, def.head_pitch_table()[i].pitch_min_rad);
    EXPECT_DOUBLE_EQ(file.head_pitch_table()[i].pitch_max_rad, def.head_pitch_table()[i].pitch_max_rad);
  }
  EXPECT_EQ(a["collision"], b["collision"]);
  EXPECT_EQ(file.name(), def.name());
}

TEST(NaoModel, NumbersMatchNaoMd) {
  const NaoModel m = nao_model_default();
  EXPECT_DOUBLE_EQ(m.lengths().upper_arm_length, 0.105);
  EXPECT_DOUBLE_EQ(m.lengths().lower_arm_length, 0.05595);  // not Kofinas' swapped 57.75
  EXPECT_DOUBLE_EQ(m.lengths().hand_offset_x, 0.05775);
  EXPECT_DOUBLE_EQ(m.joint("LShoulderRoll").min_rad, -0.314159);
  EXPECT_DOUBLE_EQ(m.joint("RShoulderRoll").min_rad, -1.32645);
  EXPECT_LT(m.joint("LElbowRoll").max_rad, 0);
  EXPECT_GT(m.joint("RElbowRoll").min_rad, 0);
  EXPECT_DOUBLE_EQ(m.joint("RWristYaw").max_velocity_rad_s, 24.6229);
  EXPECT_THROW(m.joint("LKneePitch"), NaoModelError);
}

TEST(NaoModel, HeadPitchRangeInterpolatesTheTable) {
  const NaoModel m = nao_model_default();
  for (const auto& row : m.head_pitch_table()) {
    const auto [lo, hi] = m.head_pitch_range(row.yaw_rad);
    EXPECT_NEAR(lo, std::max(row.pitch_min_rad, m.head_pitch().min_rad), 1e-12);
    EXPECT_NEAR(hi, std::min(row.pitch_max_rad, m.head_pitch().max_rad), 1e-12);
  }
  // Halfway between 27.85° and 43.32°: the mean of the two rows.
  const auto [lo, hi] = m.head_pitch_range(0.5 * (0.486074 + 0.756077));
  EXPECT_NEAR(lo, 0.5 * (-0.671951 - 0.548033), 1e-12);
  EXPECT_NEAR(hi, 0.5 * (0.422021 + 0.370010), 1e-12);
  // Beyond the table the end rows hold.
  EXPECT_NEAR(m.head_pitch_range(3.0).second, 0.330041, 1e-12);
}

TEST(NaoModel, BadModelFilesGiveClearErrors) {
  const json good = shipped_model_json();
  EXPECT_NO_THROW(nao_model_from_json(good, "m.json"));
  json j = good;
  j["joints"].erase("LElbowRoll");
  expect_model_error(j, "joints.LElbowRoll: is required");
  j = good;
  j["joints"]["LShoulderRoll"]["min_rad"] = 2.0;
  expect_model_error(j, "joints.LShoulderRoll");
  j = good;
  j["joints"]["LKnee"] = good["joints"]["HeadYaw"];
  expect_model_error(j, "unknown joint");
  j = good;
  j["lengths_mm"]["upper_arm_length"] = -1;
  expect_model_error(j, "upper_arm_length");
  j = good;
  j["lengths_mm"]["forearm"] = 5;
  expect_model_error(j, "lengths_mm.forearm: unknown key");
  j = good;
  j["lengths_mm"]["hand_offset_x"] = "57";
  expect_model_error(j, "lengths_mm.hand_offset_x: expected a number");
  j = good;
  std::swap(j["head_pitch_limits_rad"][0], j["head_pitch_limits_rad"][1]);
  expect_model_error(j, "sorted");
  j = good;
  j["collision"]["body"][0]["part"] = "leg";
  expect_model_error(j, "part must be head or torso");
  j = good;
  j["collision"]["body"][0]["a_mm"] = json::array({1, 2});
  expect_model_error(j, "array of 3 numbers");
  expect_model_error(json::array({1, 2}), "JSON object");

  const auto dir = startle::test::scratch_dir("nao-model");
  std::ofstream(dir / "trunc.json") << good.dump().substr(0, 200);
  EXPECT_THROW(load_nao_model(dir / "trunc.json"), NaoModelError);
  EXPECT_THROW(load_nao_model(dir / "absent.json"), NaoModelError);
}

TEST(NaoModel, LoadedFromTheConfigSection) {
  const auto cfg = startle::config::load_config(startle::config::default_config_path());
  const KinematicsSettings s = kinematics_settings_from_config(cfg);
  EXPECT_EQ(s.model.name(), nao_model_default().name());
  EXPECT_DOUBLE_EQ(s.control_period_s, 0.02);
  EXPECT_EQ(s.retarget.smoothing_window, 3);
  EXPECT_DOUBLE_EQ(s.head_turn.capture_offset_deg, 15);

  // A model file named in the config is used (relative to the config file).
  const auto dir = startle::test::scratch_dir("nao-model-config");
  json m = shipped_model_json();
  m["name"] = "custom";
  m["joints"]["LShoulderPitch"]["max_velocity_rad_s"] = 4.0;
  std::ofstream(dir / "my_nao.json") << m.dump();
  std::ofstream(dir / "c.json") << R"({"kinematics": {"model_file": "my_nao.json", "smoothing_window": 5}})";
  const KinematicsSettings c = kinematics_settings_from_config(startle::config::load_config(dir / "c.json"));
  EXPECT_EQ(c.model.name(), "custom");
  EXPECT_DOUBLE_EQ(c.model.joint("LShoulderPitch").max_velocity_rad_s, 4.0);
  EXPECT_EQ(c.retarget.smoothing_window, 5);
  std::ofstream(dir / "even.json") << R"({"kinematics": {"smoothing_window": 4}})";
  EXPECT_THROW(kinematics_settings_from_config(startle::config::load_config(dir / "even.json")),
               startle::config::ConfigError);
}
