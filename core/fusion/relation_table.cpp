#include "core/fusion/relation_table.hpp"

#include <fstream>
#include <sstream>

namespace startle::fusion {
using nlohmann::json;

RelationTable RelationTable::from_json(const json& document, const std::string& origin) {
  auto fail = [&](const std::string& what) { throw FusionError(origin + ": " + what); };
  if (!document.is_object()) fail("expected a JSON object");
  if (!document.contains("sound_classes") || !document["sound_classes"].is_array() || document["sound_classes"].empty())
    fail("\"sound_classes\" must be a non-empty array of strings");
  if (!document.contains("relations") || !document["relations"].is_object() || document["relations"].empty())
    fail("\"relations\" must be a non-empty object");

  RelationTable table;
  std::set<std::string> known;
  for (const auto& s : document["sound_classes"]) {
    if (!s.is_string() || s.get<std::string>().empty()) fail("\"sound_classes\" entries must be non-empty strings");
    if (!known.insert(s.get<std::string>()).second) fail("duplicate sound class \"" + s.get<std::string>() + "\"");
    table.sound_classes_.push_back(s.get<std::string>());
  }
  for (const auto& [object, sounds] : document["relations"].items()) {
    if (object.empty()) fail("empty object name");
    if (!sounds.is_array() || sounds.empty()) fail("relations." + object + " must be a non-empty array");
    std::set<std::string> related;
    for (const auto& s : sounds) {
      if (!s.is_string()) fail("relations." + object + " entries must be strings");
      const auto name = s.get<std::string>();
      if (name == "*") {
        related.insert(known.begin(), known.end());
        continue;
      }
      if (!known.count(name)) fail("relations." + object + ": unknown sound class \"" + name + "\"");
      if (!related.insert(name).second) fail("relations." + object + ": duplicate \"" + name + "\"");
    }
    table.objects_.push_back(object);
    table.relations_[object] = std::move(related);
  }
  return table;
}

RelationTable RelationTable::load(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw FusionError("cannot open relation table " + file.string());
  std::stringstream text;
  text << in.rdbuf();
  json document;
  try {
    document = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw FusionError(file.string() + ": invalid JSON: " + e.what());
  }
  return from_json(document, file.string());
}

bool RelationTable::related(const std::string& object, const std::string& sound) const {
  const auto it = relations_.find(object);
  return it != relations_.end() && it->second.count(sound) > 0;
}

std::vector<std::string> RelationTable::sounds_for(const std::string& object) const {
  const auto it = relations_.find(object);
  if (it == relations_.end()) throw FusionError("relation table has no object \"" + object + "\"");
  std::vector<std::string> out;
  for (const auto& s : sound_classes_)
    if (it->second.count(s)) out.push_back(s);
  return out;
}

std::vector<std::string> RelationTable::objects_for(const std::string& sound) const {
  std::vector<std::string> out;
  for (const auto& o : objects_)
    if (relations_.at(o).count(sound)) out.push_back(o);
  return out;
}

json RelationTable::to_json() const {
  json rel = json::object();
  for (const auto& o : objects_) rel[o] = sounds_for(o);
  return {{"sound_classes", sound_classes_}, {"relations", rel}};
}

}  // namespace startle::fusion
