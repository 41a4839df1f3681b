// The JSON form of a group comparison, shared by `startle analyze --json` and the study results
// API: {"items": {name: {"groups": {label: descriptives}, "student", "welch", "mann_whitney",
// "cohen_d"}}}, keys in data order; undefined statistics (NaN, too few answers) are null.
#pragma once
#include <nlohmann/json.hpp>
#include <vector>

#include "core/study/group_comparison.hpp"

namespace startle::server::study {

nlohmann::ordered_json descriptives_json(const startle::study::Descriptives& d);
nlohmann::ordered_json comparison_json(const std::vector<startle::study::ItemComparison>& comparisons);

}  // namespace startle::server::study
