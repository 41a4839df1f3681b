// Scenarios (config/scenarios/*.json): a recorded sound placed at an azimuth/elevation/distance,
// the room (reverberation, noise), the scene of real photos around the robot, and the verdict
// the trial should reach. Loaded and validated here; SimRobot and FearModule play them.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/robot/scene_camera.hpp"

namespace startle::pipeline {

struct Scenario {
  std::string name;
  std::string description;
  std::filesystem::path file;         // where it was loaded from
  std::filesystem::path sound_file;   // read in place (a Debian package's file)
  std::string sound_source;           // provenance and licence, for people
  std::string sound_class;            // what the sound is (ground truth)
  double azimuth_deg = 0, elevation_deg = 0, distance_m = 2;
  double gain_db = 0;
  double rt60_s = 0;
  double noise_dbfs = -60;            // room noise at the microphones
  double max_seconds = 4;             // longer recordings are cut here
  std::vector<robot::SceneObjectSpec> objects;
  std::string expected_verdict;       // an object name or "not in view"
  nlohmann::json document;            // as validated (defaults filled)
};

// The JSON schema a scenario file must satisfy (startle's schema subset).
const nlohmann::json& scenario_schema();

// Throws config::ConfigError (naming the file and the JSON path) for a bad document.
Scenario parse_scenario(const nlohmann::json& document, const std::string& origin, const std::filesystem::path& base_dir);
Scenario load_scenario(const std::filesystem::path& file);
// Every *.json in `dir`, sorted by name; throws on the first bad one.
std::vector<Scenario> load_scenarios(const std::filesystem::path& dir);
// `name` is a scenario name in `dir` or a path to a scenario file.
Scenario find_scenario(const std::filesystem::path& dir, const std::string& name);

}  // namespace startle::pipeline
