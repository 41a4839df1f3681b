// The paper's 14 sound classes (snake_case, in the paper's order) and the name aliases that the
// dataset readers accept (ESC-50 categories, NIGENS folder names).
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace startle::sound {

const std::vector<std::string>& paper_class_names();
bool is_paper_class(const std::string& name);

// Maps a dataset's class name ("dog", "femaleScream", "door_wood_knock", "Crying Baby") to a paper
// class, or nullopt when it is not one of the 14.
std::optional<std::string> to_paper_class(const std::string& dataset_name);

}  // namespace startle::sound
