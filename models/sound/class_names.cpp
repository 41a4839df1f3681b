#include "models/sound/class_names.hpp"

#include <algorithm>
#include <cctype>
#include <map>

namespace startle::sound {

const std::vector<std::string>& paper_class_names() {
  static const std::vector<std::string> names{"thunderstorm", "glass_breaking", "siren", "car_horn", "dog_bark",
                                              "door_wood_knock", "door_wood_creaks", "crying_baby", "sneezing", "clapping",
                                              "coughing", "laughing", "female_scream", "male_scream"};
  return names;
}

bool is_paper_class(const std::string& name) {
  const auto& n = paper_class_names();
  return std::find(n.begin(), n.end(), name) != n.end();
}

std::optional<std::string> to_paper_class(const std::string& dataset_name) {
  // camelCase, spaces and dashes -> snake_case, lower case.
  std::string s;
  for (std::size_t i = 0; i < dataset_name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(dataset_name[i]);
    if (std::isupper(c) && i > 0 && std::islower(static_cast<unsigned char>(dataset_name[i - 1]))) s += '_';
    if (c == ' ' || c == '-') s += '_';
    else s += static_cast<char>(std::tolower(c));
  }
  if (is_paper_class(s)) return s;
  static const std::map<std::string, std::string> aliases{
      {"dog", "dog_bark"}, {"dog_barking", "dog_bark"}, {"baby", "crying_baby"}, {"baby_crying", "crying_baby"},
      {"knock", "door_wood_knock"}, {"door_knock", "door_wood_knock"}, {"door_creak", "door_wood_creaks"},
      {"glass_break", "glass_breaking"}, {"cough", "coughing"}, {"sneeze", "sneezing"}, {"clap", "clapping"},
      {"laugh", "laughing"}, {"laughter", "laughing"}, {"thunder", "thunderstorm"}, {"horn", "car_horn"},
      {"applause", "clapping"}};
  auto it = aliases.find(s);
  if (it != aliases.end()) return it->second;
  return std::nullopt;
}

}  // namespace startle::sound
