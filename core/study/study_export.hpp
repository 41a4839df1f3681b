// CSV exports of a study: "long" (every answer row ever given, history included) and "wide"
// (one row per participant, latest answer per item — the layout `startle analyze` reads).
// Participants appear by number, never by token (tokens are their credentials).
#pragma once
#include <cstdint>
#include <string>

#include "core/study/study_results.hpp"
#include "core/study/study_store.hpp"

namespace startle::study {

// Columns: answer_id, participant, group, item, value, current, instrument_id,
// instrument_version, answered_at, completed. `current` is 1 for the row that counts.
std::string export_long_csv(const StudyStore& store, std::int64_t study_id);

// Columns: participant, group, then one per item in instrument order (empty = unanswered).
std::string export_wide_csv(const StudyResults& results);

}  // namespace startle::study
