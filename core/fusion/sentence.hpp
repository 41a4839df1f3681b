// What NAO says once it has decided: "I think it was the dog." or, when the source is not in
// view, "I can't see what made that sound." (and, when the sound itself was unsure, says so).
#pragma once
#include <string>

#include "core/fusion/source_scorer.hpp"

namespace startle::fusion {

// The noun phrase for an object class ("the dog", "the TV", "that person"); unknown classes
// read as "the <name>" with underscores as spaces.
std::string object_phrase(const std::string& object);

std::string verdict_sentence(const Verdict& verdict);

}  // namespace startle::fusion
