#include "core/config/config_loader.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/config/config_error.hpp"
#include "core/config/redacted.hpp"
#include "core/config/schema_validator.hpp"

namespace startle::config {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file.string(), "", "cannot open file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Turns nlohmann's byte offset into "line L, column C" so the user can find the mistake.
std::string position_of(const std::string& text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < text.size() && i + 1 < byte; ++i) {
    if (text[i] == '\n') { ++line; col = 1; } else { ++col; }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

json parse_json_file(const fs::path& file) {
  const std::string text = read_text(file);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    const auto colon = what.rfind(": ");
    throw ConfigError(file.string(), "", "invalid JSON at " + position_of(text, e.byte) +
                                             (colon == std::string::npos ? "" : " (" + what.substr(colon + 2) + ")"));
  }
}

}  // namespace

const json& Config::at(const std::string& dotted_path) const {
  const json* node = &root;
  std::stringstream parts(dotted_path);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node->is_object() || !node->contains(part)) throw ConfigError(file.string(), dotted_path, "not set");
    node = &(*node)[part];
  }
  return *node;
}

json redacted(const json& root) {
  json out = root;
  if (out.contains("server") && out["server"].is_object() && out["server"].contains("operator_token") &&
      out["server"]["operator_token"].is_string() && !out["server"]["operator_token"].get<std::string>().empty())
    out["server"]["operator_token"] = "(set)";
  return out;
}

fs::path startle_home() {
  if (const char* env = std::getenv("STARTLE_HOME"); env && *env) return fs::path(env);
  return fs::path(STARTLE_SOURCE_DIR);
}

fs::path default_config_path() { return startle_home() / "config" / "default.json"; }
fs::path default_schema_dir() { return startle_home() / "config" / "schema"; }

json load_schema(const fs::path& schema_dir) {
  json schema = {{"type", "object"}, {"properties", json::object()}, {"additionalProperties", false}};
  if (!fs::is_directory(schema_dir)) throw ConfigError(schema_dir.string(), "", "schema directory not found");
  for (const auto& entry : fs::directory_iterator(schema_dir)) {
    const std::string name = entry.path().filename().string();
    const std::string suffix = ".schema.json";
    if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    schema["properties"][name.substr(0, name.size() - suffix.size())] = parse_json_file(entry.path());
  }
  return schema;
}

void apply_override(json& document, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set", assignment, "expected KEY.PATH=VALUE");
  const std::string key = assignment.substr(0, eq);
  const std::string raw = assignment.substr(eq + 1);
  json value = json::parse(raw, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = raw;
  json* node = &document;
  std::stringstream parts(key);
  std::string part;
  std::vector<std::string> keys;
  while (std::getline(parts, part, '.')) {
    if (part.empty()) throw ConfigError("--set", key, "empty path component");
    keys.push_back(part);
  }
  for (size_t i = 0; i + 1 < keys.size(); ++i) {
    if (!node->contains(keys[i])) (*node)[keys[i]] = json::object();
    node = &(*node)[keys[i]];
    if (!node->is_object()) throw ConfigError("--set", key, "'" + keys[i] + "' is not an object");
  }
  (*node)[keys.back()] = value;
}

namespace {

// Settings that once had two keys (with different defaults) or did nothing. Each now has one key;
// a config that still uses an old one is refused with the key to use instead, so that no file
// silently keeps a setting the product no longer reads.
struct RetiredKey {
  const char* path;    // dotted
  const char* advice;  // what to do instead
};
constexpr RetiredKey kRetiredKeys[] = {
    {"pipeline.detector", "use detector.model instead"},
    {"pipeline.sound_model", "use sound.model instead"},
    {"pipeline.motion_models", "use motion.models_dir instead"},
    {"pipeline.sensitivity", "use audio.sensitivity instead"},
    {"pipeline.control_period_s", "use kinematics.control_period_s instead"},
    {"pipeline.merge_bearing_deg", "use detector.merge_tolerance_deg instead"},
    {"detector.capture_offset_deg", "use kinematics.head_turn.capture_offset_deg instead"},
    {"detector.camera", "use sim.camera instead (NAO's own frames carry their field of view)"},
    {"sim.sample_rate", "use audio.sample_rate instead"},
    {"audio.early_clip_s", "use audio.early_clips_s instead (a list of decision points, e.g. [1.0, 1.5, 2.0]; [] = none)"},
    {"robot.naoqi.connect_timeout_s", "remove it: it never had an effect (startle waits for the bridge as long as it runs)"},
};

void refuse_retired_keys(const json& document, const std::string& origin) {
  for (const auto& r : kRetiredKeys) {
    const json* node = &document;
    std::stringstream parts(r.path);
    std::string part;
    bool present = true;
    while (present && std::getline(parts, part, '.')) {
      present = node->is_object() && node->contains(part);
      if (present) node = &(*node)[part];
    }
    if (present) throw ConfigError(origin, r.path, std::string("this key is gone; ") + r.advice);
  }
}

bool has_key(const json& document, const char* section, const char* key) {
  return document.contains(section) && document[section].is_object() && document[section].contains(key);
}

// What a server writes goes under server.data_dir unless the config says otherwise, so that two
// servers with their own data dirs never share (or overwrite) each other's files.
void derive_data_paths(const json& document, json& root) {
  if (!root.contains("server") || !root["server"].contains("data_dir")) return;
  const fs::path data_dir = root["server"]["data_dir"].get<std::string>();
  if (root.contains("pipeline") && !has_key(document, "pipeline", "clip_dir"))
    root["pipeline"]["clip_dir"] = (data_dir / "clips").string();
  if (root.contains("sim") && !has_key(document, "sim", "speech_dir"))
    root["sim"]["speech_dir"] = (data_dir / "speech").string();
}

}  // namespace

Config validate_config(const json& document, const std::string& origin, const fs::path& path_base,
                       const fs::path& schema_dir) {
  refuse_retired_keys(document, origin);
  const json schema = load_schema(schema_dir);
  ValidationContext ctx{origin, path_base, schema_dir.parent_path()};
  json root = validate(document, schema, ctx);
  derive_data_paths(document, root);
  return Config{fs::path(origin), std::move(root)};
}

Config load_config(const fs::path& file, const std::vector<std::string>& overrides, const fs::path& schema_dir) {
  json document = parse_json_file(file);
  if (!document.is_object()) throw ConfigError(file.string(), "", "expected a JSON object at the top level");
  for (const auto& o : overrides) apply_override(document, o);
  const fs::path base = fs::absolute(file).parent_path();
  Config cfg = validate_config(document, file.string(), base, schema_dir);
  cfg.file = file;
  return cfg;
}

}  // namespace startle::config
