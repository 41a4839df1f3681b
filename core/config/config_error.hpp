// The error every config problem becomes: one line naming the file, the JSON path and the reason.
#pragma once
#include <stdexcept>
#include <string>

namespace startle::config {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& json_path, const std::string& reason)
      : std::runtime_error(file + ": " + (json_path.empty() ? std::string("(root)") : json_path) +
                           ": " + reason),
        json_path_(json_path), reason_(reason) {}
  const std::string& json_path() const { return json_path_; }  // "" for the document itself
  const std::string& reason() const { return reason_; }

 private:
  std::string json_path_, reason_;
};

}  // namespace startle::config
