// The scenarios the operator can run: built-in ones (config/scenarios/*.json, read-only) and
// user ones created through the API (<data_dir>/scenarios/<name>/scenario.json plus uploaded
// sound and photos, referenced by relative file names).
#pragma once
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "server/api/request_body.hpp"

namespace startle::server {

class ScenarioLibrary {
 public:
  ScenarioLibrary(std::filesystem::path builtin_dir, std::filesystem::path user_dir);

  static bool valid_name(const std::string& name);

  nlohmann::json list() const;
  std::optional<nlohmann::json> get(const std::string& name) const;
  std::optional<std::filesystem::path> file_of(const std::string& name) const;
  // Creates or replaces a user scenario; returns true when it was created. HttpError 409 for a
  // built-in name, 400 for bad names, oversized or dangling file references.
  bool put(const std::string& name, const nlohmann::json& scenario, const std::vector<FormPart>& files);
  bool remove(const std::string& name);  // false if unknown; 409 for built-in
  std::optional<std::filesystem::path> user_file(const std::string& name, const std::string& file) const;

 private:
  std::filesystem::path builtin_dir_, user_dir_;
  mutable std::mutex mutex_;
};

}  // namespace startle::server
