// A study's answers as analysis input: the latest answer per participant and item (earlier
// rows are history), per-participant subscale scores with reverse keying, and Cronbach's
// alpha per subscale. A study that rates per video is analysed for one video (`video`), or,
// without one, on each participant's mean over the videos they rated, so that every
// participant is still one independent row of the group comparison.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/study/descriptives.hpp"
#include "core/study/group_comparison.hpp"
#include "core/study/reliability.hpp"
#include "core/study/study_store.hpp"

namespace startle::study {

struct SubscaleResult {
  std::string id;
  std::string name;
  std::vector<std::string> items;
  AlphaResult alpha;  // over all included participants
};

struct StudyResults {
  StoredStudy study;
  std::optional<std::size_t> video;       // the one video analysed (per-video ratings only)
  std::vector<Participant> participants;  // included ones, in row order of `items`
  std::vector<std::map<std::size_t, std::string>> watched;  // per participant: video -> when watched
  GroupedData items;                      // [participant][item], instrument order
  GroupedData subscale_scores;            // [participant][subscale]: mean of keyed items
  std::vector<SubscaleResult> subscales;
  std::vector<Descriptives> describe_item(std::size_t item) const;  // per study group, definition order
};

// StudyError::not_found for an unknown study; StudyError::invalid for a `video` the study does
// not have or a study rated once. With `completed_only`, participants who have not submitted
// are left out.
StudyResults study_results(const StudyStore& store, std::int64_t study_id, bool completed_only = true,
                           std::optional<std::size_t> video = std::nullopt);

}  // namespace startle::study
