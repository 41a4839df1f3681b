// Loads a startle config file: parse, apply `--set a.b=value` overrides, validate against the
// section schemas in config/schema/ (one `<section>.schema.json` each), fill defaults and
// resolve paths relative to the config file.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace startle::config {

struct Config {
  std::filesystem::path file;  // the file it came from (empty for built-in defaults)
  nlohmann::json root;         // validated, defaults filled, paths absolute

  // The value at a dotted path ("server.port"); throws ConfigError if absent.
  const nlohmann::json& at(const std::string& dotted_path) const;
};

// Where startle's own files live (config/, models/, web/): $STARTLE_HOME, else the source tree.
std::filesystem::path startle_home();
std::filesystem::path default_config_path();   // <home>/config/default.json
std::filesystem::path default_schema_dir();    // <home>/config/schema

// The combined schema (a JSON-Schema object whose properties are the sections).
nlohmann::json load_schema(const std::filesystem::path& schema_dir = default_schema_dir());

// Parses "a.b.c=value"; the value is read as JSON when it parses, else as a string.
void apply_override(nlohmann::json& document, const std::string& assignment);

Config load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides = {},
                   const std::filesystem::path& schema_dir = default_schema_dir());

// Validates an in-memory document (e.g. a config update sent to the server). `origin` is named
// in errors; relative paths resolve against `path_base`.
Config validate_config(const nlohmann::json& document, const std::string& origin,
                       const std::filesystem::path& path_base,
                       const std::filesystem::path& schema_dir = default_schema_dir());

}  // namespace startle::config
