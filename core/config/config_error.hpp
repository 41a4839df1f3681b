// The error every config problem becomes: one line naming the file, the JSON path and the reason.
#pragma once
#include <stdexcept>
#include <string>

namespace startle::config {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& json_path, const std::string& reason)
      : std::runtime_error(file + ": " + (json_path.empty() ? std::string("(root)") : json_path) +
                           ": " + reason) {}
};

}  // namespace startle::config
