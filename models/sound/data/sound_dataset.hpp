// Labelled sound datasets on disk -> clips in memory. Three layouts: (a) startle's
// metadata.csv + class folders (../shared/data/sounds), (b) ESC-50 (meta/esc50.csv + audio/),
// (c) plain folder-per-class (e.g. NIGENS). Labels are mapped to the paper's classes; clips are
// resampled and mono-mixed on load; unreadable files are skipped and counted, never fatal.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace startle::sound::data {

inline constexpr const char* kBackgroundLabel = "_background";

struct ClipRecord {
  std::filesystem::path file;
  std::string label;   // a paper class name, or kBackgroundLabel
  std::string source;  // where it came from (source repo / dataset), for per-source accuracy
  std::string group;   // recording id: takes/windows of one recording share it (k-fold never splits a group)
};

struct DatasetIndex {
  std::vector<ClipRecord> records;
  std::vector<std::string> skipped;  // one reason per row that could not be used
};

enum class Layout { automatic, metadata_csv, esc50, class_folders };

// Detects the layout when `layout` is automatic. Throws std::runtime_error when `dir` holds none.
DatasetIndex index_dataset(const std::filesystem::path& dir, Layout layout = Layout::automatic);

// The recording a metadata.csv row belongs to: ESC-50 / UrbanSound8K / "freesound:" ids give the
// Freesound recording; otherwise the file inside its source repository.
std::string recording_group(const std::string& source_repo, const std::string& source_path, const std::string& original_id);

struct Clip {
  ClipRecord record;
  std::vector<float> samples;  // mono, at the requested rate
};

struct LoadedDataset {
  std::vector<Clip> clips;        // labelled clips (paper classes)
  std::vector<Clip> background;   // kBackgroundLabel clips
  std::vector<std::string> skipped;  // index problems + files that failed to decode
};

// Clips longer than max_seconds are cut to their first max_seconds.
LoadedDataset load_dataset(const DatasetIndex& index, int sample_rate, double max_seconds = 30.0);

}  // namespace startle::sound::data
