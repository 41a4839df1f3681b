// The labels file that sorts recorded clips into fear classes (`startle label motion` writes it,
// `startle train motion --real DIR --labels FILE` reads it): CSV with a header and one row per
// clip — clip (the clip's id = file stem), subject, fear_class (empty = none), rule, and the peak
// pose the rule saw. A reviewer may edit fear_class by hand; the reader checks every name.
#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "models/motion/fear_class_rule.hpp"
#include "models/motion/motion_clip.hpp"

namespace startle::motion {

struct FearLabelRow {
  std::string clip, subject;
  FearClassVerdict verdict;
};

void write_fear_labels(const std::filesystem::path& file, const std::vector<FearLabelRow>& rows);

// clip id → fear class ("" for none). Throws MotionDataError naming file:line for a missing
// column, a duplicate clip, or a class not in `known_classes`.
std::map<std::string, std::string> read_fear_labels(const std::filesystem::path& file,
                                                    const std::vector<std::string>& known_classes);

// The clips the labels give a class, with fear_class set; a clip the labels do not list is an
// error (the file was made for another folder), a listed clip missing from `clips` is ignored.
std::vector<MotionClip> apply_fear_labels(const std::vector<MotionClip>& clips,
                                          const std::map<std::string, std::string>& labels,
                                          const std::string& labels_origin);

}  // namespace startle::motion
