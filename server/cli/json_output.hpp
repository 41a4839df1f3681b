// How commands report results: with --json the last line of stdout is one compact JSON object
// (that is how results are checked); without it, an indented, human-readable form.
#pragma once
#include <iostream>
#include <nlohmann/json.hpp>

namespace startle::cli {

inline void print_result(const nlohmann::json& result, bool json) {
  if (json) std::cout << result.dump() << std::endl;
  else std::cout << result.dump(2) << std::endl;
}

}  // namespace startle::cli
