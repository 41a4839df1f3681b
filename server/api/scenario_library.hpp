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

// What a user scenario may name: the sound classifier's classes and the scene objects the
// configured detector can report (the targets of its class map). A verdict is one of those
// objects or "not in view".
struct ScenarioVocabulary {
  std::vector<std::string> sound_classes;
  std::vector<std::string> objects;
  nlohmann::json to_json() const;
};

class ScenarioLibrary {
 public:
  ScenarioLibrary(std::filesystem::path builtin_dir, std::filesystem::path user_dir, ScenarioVocabulary vocabulary = {});

  static bool valid_name(const std::string& name);
  const ScenarioVocabulary& vocabulary() const { return vocabulary_; }
  // Throws HttpError 422 {"field": JSON path, "value", "allowed"?} for a scenario that is not
  // valid (schema, or a class / object / verdict outside the vocabulary); `name` must match.
  void validate(const std::string& name, const nlohmann::json& scenario) const;

  nlohmann::json list() const;
  std::optional<nlohmann::json> get(const std::string& name) const;
  std::optional<std::filesystem::path> file_of(const std::string& name) const;
  // Creates or replaces a user scenario; returns true when it was created. HttpError 409 for a
  // built-in name, 400 for bad names, oversized or dangling file references, 422 for a scenario
  // validate() refuses — nothing is stored then.
  bool put(const std::string& name, const nlohmann::json& scenario, const std::vector<FormPart>& files);
  bool remove(const std::string& name);  // false if unknown; 409 for built-in
  std::optional<std::filesystem::path> user_file(const std::string& name, const std::string& file) const;

 private:
  std::filesystem::path builtin_dir_, user_dir_;
  ScenarioVocabulary vocabulary_;
  mutable std::mutex mutex_;
};

}  // namespace startle::server
