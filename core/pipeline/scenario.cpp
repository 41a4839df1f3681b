#include "core/pipeline/scenario.hpp"

#include "core/util/json_limits.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/config/config_error.hpp"
#include "core/config/schema_validator.hpp"

namespace startle::pipeline {
using nlohmann::json;

const json& scenario_schema() {
  static const json schema = json::parse(R"({
    "type": "object",
    "required": ["name", "sound", "scene", "expected_verdict"],
    "properties": {
      "name": {"type": "string", "minLength": 1},
      "description": {"type": "string", "default": ""},
      "sound": {"type": "object", "required": ["file", "class", "azimuth_deg"], "properties": {
        "file": {"type": "string", "format": "path", "minLength": 1},
        "source": {"type": "string", "default": ""},
        "class": {"type": "string", "minLength": 1},
        "azimuth_deg": {"type": "number", "minimum": -180, "maximum": 180},
        "elevation_deg": {"type": "number", "minimum": -90, "maximum": 90, "default": 0},
        "distance_m": {"type": "number", "minimum": 0.3, "maximum": 30, "default": 2},
        "gain_db": {"type": "number", "minimum": -40, "maximum": 40, "default": 0},
        "max_seconds": {"type": "number", "minimum": 0.2, "maximum": 10, "default": 4}
      }},
      "room": {"type": "object", "properties": {
        "rt60_s": {"type": "number", "minimum": 0, "maximum": 2, "default": 0},
        "noise_dbfs": {"type": "number", "minimum": -120, "maximum": -10, "default": -60}
      }},
      "scene": {"type": "object", "required": ["objects"], "properties": {
        "objects": {"type": "array", "maxItems": 32, "items": {"type": "object",
          "required": ["object", "photo", "azimuth_deg"], "properties": {
            "object": {"type": "string", "minLength": 1},
            "photo": {"type": "string", "format": "path", "minLength": 1},
            "source": {"type": "string", "default": "", "description": "where the photo comes from and its licence"},
            "crop": {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1}, "minItems": 4, "maxItems": 4,
                     "default": [0, 0, 1, 1], "description": "x, y, width, height as fractions of the photo"},
            "azimuth_deg": {"type": "number", "minimum": -180, "maximum": 180},
            "distance_m": {"type": "number", "minimum": 0.3, "maximum": 30, "default": 2},
            "height_m": {"type": "number", "minimum": 0.05, "maximum": 5, "default": 0.6},
            "base_height_m": {"type": "number", "minimum": 0, "maximum": 3, "default": 0}
          }}}
      }},
      "expected_verdict": {"type": "string", "minLength": 1}
    }
  })");
  return schema;
}

Scenario parse_scenario(const json& document, const std::string& origin, const std::filesystem::path& base_dir) {
  const json d = config::validate(document, scenario_schema(), {origin, base_dir, base_dir});
  Scenario s;
  s.document = d;
  s.name = d["name"];
  s.description = d["description"];
  const auto& snd = d["sound"];
  s.sound_file = snd["file"].get<std::string>();
  s.sound_source = snd["source"];
  s.sound_class = snd["class"];
  s.azimuth_deg = snd["azimuth_deg"];
  s.elevation_deg = snd["elevation_deg"];
  s.distance_m = snd["distance_m"];
  s.gain_db = snd["gain_db"];
  s.max_seconds = snd["max_seconds"];
  const json room = d.contains("room") ? d["room"] : json{{"rt60_s", 0.0}, {"noise_dbfs", -60.0}};
  s.rt60_s = room["rt60_s"];
  s.noise_dbfs = room["noise_dbfs"];
  for (const auto& o : d["scene"]["objects"]) {
    robot::SceneObjectSpec spec;
    spec.object = o["object"];
    spec.photo = o["photo"].get<std::string>();
    const auto c = o["crop"].get<std::vector<double>>();
    spec.crop = cv::Rect2d(c[0], c[1], c[2], c[3]);
    if (c[0] + c[2] > 1.0 + 1e-9 || c[1] + c[3] > 1.0 + 1e-9 || c[2] <= 0 || c[3] <= 0)
      throw config::ConfigError(origin, "scene.objects.crop", "crop must be a non-empty box inside the photo");
    spec.azimuth_deg = o["azimuth_deg"];
    spec.distance_m = o["distance_m"];
    spec.height_m = o["height_m"];
    spec.base_height_m = o["base_height_m"];
    s.objects.push_back(std::move(spec));
  }
  s.expected_verdict = d["expected_verdict"];
  return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw config::ConfigError(file.string(), "", "cannot open scenario file");
  std::stringstream text;
  text << in.rdbuf();
  auto parsed = util::parse_json_limited(text.str());
  if (!parsed.ok()) throw config::ConfigError(file.string(), "", "invalid JSON: " + parsed.error);
  auto s = parse_scenario(parsed.value, file.string(), file.parent_path());
  s.file = file;
  return s;
}

std::vector<Scenario> load_scenarios(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) throw config::ConfigError(dir.string(), "", "scenario directory not found");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<Scenario> out;
  for (const auto& f : files) out.push_back(load_scenario(f));
  return out;
}

Scenario find_scenario(const std::filesystem::path& dir, const std::string& name) {
  if (name.find('/') != std::string::npos || (name.size() > 5 && name.substr(name.size() - 5) == ".json"))
    return load_scenario(name);
  for (auto& s : load_scenarios(dir))
    if (s.name == name) return s;
  throw std::invalid_argument("no scenario named \"" + name + "\" in " + dir.string());
}

}  // namespace startle::pipeline
