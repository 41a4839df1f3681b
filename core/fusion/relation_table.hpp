// Table 1 of the paper as data: which sound classes each visually detected object can make.
// Only (sound, object) pairs in this table are candidates for Eq. 2.
#pragma once
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace startle::fusion {

class FusionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RelationTable {
 public:
  RelationTable() = default;

  // {"sound_classes": [...], "relations": {"dog": ["dog_bark", ...], "television": ["*"]}}.
  // "*" stands for every sound class. Unknown sounds, empty lists and duplicates are errors.
  static RelationTable from_json(const nlohmann::json& document, const std::string& origin = "relations");
  static RelationTable load(const std::filesystem::path& file);

  bool related(const std::string& object, const std::string& sound) const;
  bool knows_object(const std::string& object) const { return relations_.count(object) > 0; }
  // Objects, alphabetically.
  const std::vector<std::string>& objects() const { return objects_; }
  const std::vector<std::string>& sound_classes() const { return sound_classes_; }
  // The sounds an object can make, in sound_classes() order; throws FusionError for an unknown object.
  std::vector<std::string> sounds_for(const std::string& object) const;
  // The objects that can make a sound, in objects() order.
  std::vector<std::string> objects_for(const std::string& sound) const;

  nlohmann::json to_json() const;

 private:
  std::vector<std::string> sound_classes_;
  std::vector<std::string> objects_;
  std::map<std::string, std::set<std::string>> relations_;
};

}  // namespace startle::fusion
