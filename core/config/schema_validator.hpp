// Validates a JSON document against the small JSON-Schema subset startle's config schemas use,
// fills in defaults and resolves "format": "path" strings. Unknown keys are errors.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace startle::config {

struct ValidationContext {
  std::string file;                     // named in every error
  std::filesystem::path path_base;      // relative paths written in the document resolve here
  std::filesystem::path default_base;   // relative paths taken from schema defaults resolve here
};

// Supported keywords: type (string or list), enum, properties, required, additionalProperties
// (false by default for objects: unknown keys are errors; or a schema for free-form maps),
// items, minItems, maxItems, minimum, maximum, minLength, default, format: "path", description.
// Throws ConfigError naming the JSON path. Returns the document with defaults filled in.
nlohmann::json validate(const nlohmann::json& document, const nlohmann::json& schema,
                        const ValidationContext& ctx);

}  // namespace startle::config
