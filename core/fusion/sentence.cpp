#include "core/fusion/sentence.hpp"

#include <algorithm>
#include <map>

namespace startle::fusion {

std::string object_phrase(const std::string& object) {
  static const std::map<std::string, std::string> phrases = {
      {"dog", "the dog"},   {"window", "the window"}, {"door", "the door"},
      {"human", "that person"}, {"television", "the TV"}};
  if (const auto it = phrases.find(object); it != phrases.end()) return it->second;
  std::string spaced = object;
  std::replace(spaced.begin(), spaced.end(), '_', ' ');
  return "the " + spaced;
}

std::string verdict_sentence(const Verdict& verdict) {
  if (!verdict.in_view && verdict.reason == "sound unsure") return "I'm not sure what that sound was, and I can't see what made it.";
  if (!verdict.in_view) return "I can't see what made that sound.";
  return "I think it was " + object_phrase(verdict.object) + ".";
}

}  // namespace startle::fusion
