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
// instrument_version, answered_at, completed, video_index, video_id, video_position,
// video_watched_at. `current` is 1 for the row that counts. The video columns name the video a
// per-video rating is about (its index in the study, its source, its 1-based position in that
// participant's order, when they watched it to the end); they are empty for ratings given once.
std::string export_long_csv(const StudyStore& store, std::int64_t study_id);

// Columns: participant, group, then one per item in instrument order (empty = unanswered).
// Results for one video (per-video ratings) also carry video_id, video_position (in that
// participant's order) and watched (1/0) after the group.
std::string export_wide_csv(const StudyResults& results);

}  // namespace startle::study
