#include "models/sound/data/sound_dataset.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <regex>
#include <stdexcept>

#include "core/audio/audio_io.hpp"
#include "models/sound/class_names.hpp"
#include "models/sound/data/csv_reader.hpp"

namespace startle::sound::data {
namespace fs = std::filesystem;
namespace {

bool is_audio_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".wav" || ext == ".flac" || ext == ".ogg";
}

DatasetIndex index_metadata_csv(const fs::path& dir) {
  const auto table = read_csv(dir / "metadata.csv");
  const std::size_t c_file = table.column("file"), c_class = table.column("class");
  auto optional_column = [&](const std::string& name) -> std::ptrdiff_t {
    for (std::size_t i = 0; i < table.header.size(); ++i)
      if (table.header[i] == name) return static_cast<std::ptrdiff_t>(i);
    return -1;
  };
  const auto c_repo = optional_column("source_repo"), c_path = optional_column("source_path"), c_id = optional_column("original_id");
  DatasetIndex index;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    const std::string where = "metadata.csv row " + std::to_string(r + 2);
    if (row.size() != table.header.size()) {
      index.skipped.push_back(where + ": " + std::to_string(row.size()) + " fields, header has " + std::to_string(table.header.size()));
      continue;
    }
    auto get = [&](std::ptrdiff_t c) { return c < 0 ? std::string() : row[static_cast<std::size_t>(c)]; };
    ClipRecord rec;
    rec.file = dir / row[c_file];
    const std::string& cls = row[c_class];
    if (cls == kBackgroundLabel) {
      rec.label = kBackgroundLabel;
    } else if (auto mapped = to_paper_class(cls)) {
      rec.label = *mapped;
    } else {
      index.skipped.push_back(where + ": class \"" + cls + "\" is not one of the paper's 14");
      continue;
    }
    rec.source = c_repo >= 0 && !get(c_repo).empty() ? get(c_repo) : fs::path(row[c_file]).parent_path().string();
    rec.group = recording_group(get(c_repo), get(c_path).empty() ? row[c_file] : get(c_path), get(c_id));
    index.records.push_back(std::move(rec));
  }
  return index;
}

DatasetIndex index_esc50(const fs::path& dir) {
  const auto table = read_csv(dir / "meta" / "esc50.csv");
  const std::size_t c_file = table.column("filename"), c_cat = table.column("category");
  std::ptrdiff_t c_src = -1;
  for (std::size_t i = 0; i < table.header.size(); ++i)
    if (table.header[i] == "src_file") c_src = static_cast<std::ptrdiff_t>(i);
  DatasetIndex index;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    if (row.size() != table.header.size()) {
      index.skipped.push_back("esc50.csv row " + std::to_string(r + 2) + ": wrong field count");
      continue;
    }
    auto mapped = to_paper_class(row[c_cat]);
    if (!mapped) continue;  // ESC-50 has 50 categories; only the paper's are used (not an error)
    ClipRecord rec;
    rec.file = dir / "audio" / row[c_file];
    rec.label = *mapped;
    rec.source = "ESC-50";
    rec.group = c_src >= 0 ? "freesound:" + row[static_cast<std::size_t>(c_src)] : recording_group("", row[c_file], "ESC-50 " + row[c_file]);
    index.records.push_back(std::move(rec));
  }
  return index;
}

DatasetIndex index_class_folders(const fs::path& dir) {
  DatasetIndex index;
  std::vector<fs::path> folders;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) folders.push_back(e.path());
  std::sort(folders.begin(), folders.end());
  for (const auto& folder : folders) {
    const std::string name = folder.filename().string();
    std::string label;
    if (name == kBackgroundLabel) label = kBackgroundLabel;
    else if (auto mapped = to_paper_class(name)) label = *mapped;
    else continue;  // other classes of a bigger dataset (e.g. NIGENS "piano")
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(folder))
      if (e.is_regular_file() && is_audio_file(e.path())) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) index.records.push_back({f, label, dir.filename().string() + "/" + name, name + "/" + f.stem().string()});
  }
  return index;
}

}  // namespace

std::string recording_group(const std::string& source_repo, const std::string& source_path, const std::string& original_id) {
  static const std::regex esc50(R"(ESC-50 \d+-(\d+)-[A-Z]+-\d+)");
  static const std::regex urban(R"(UrbanSound8K (\d+)-\d+-\d+-\d+)");
  static const std::regex freesound(R"(freesound:(\d+))");
  std::smatch m;
  if (std::regex_search(original_id, m, esc50) || std::regex_search(original_id, m, urban) || std::regex_search(original_id, m, freesound))
    return "freesound:" + m[1].str();
  return source_repo + ":" + source_path;
}

DatasetIndex index_dataset(const fs::path& dir, Layout layout) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a directory");
  if (layout == Layout::automatic) {
    if (fs::exists(dir / "metadata.csv")) layout = Layout::metadata_csv;
    else if (fs::exists(dir / "meta" / "esc50.csv")) layout = Layout::esc50;
    else layout = Layout::class_folders;
  }
  DatasetIndex index;
  switch (layout) {
    case Layout::metadata_csv: index = index_metadata_csv(dir); break;
    case Layout::esc50: index = index_esc50(dir); break;
    default: index = index_class_folders(dir); break;
  }
  if (index.records.empty())
    throw std::runtime_error(dir.string() + ": no clips of the paper's classes found (expected metadata.csv, meta/esc50.csv or class folders)");
  return index;
}

LoadedDataset load_dataset(const DatasetIndex& index, int sample_rate, double max_seconds) {
  LoadedDataset out;
  out.skipped = index.skipped;
  const std::size_t max_frames = static_cast<std::size_t>(max_seconds * sample_rate);
  for (const auto& rec : index.records) {
    try {
      auto clip = audio::read_audio_resampled(rec.file, sample_rate, true);
      std::vector<float> mono = clip.mono();
      if (mono.empty()) throw std::runtime_error("no samples");
      if (mono.size() > max_frames) mono.resize(max_frames);
      for (float v : mono)
        if (!std::isfinite(v)) throw std::runtime_error("non-finite samples");
      Clip c{rec, std::move(mono)};
      (rec.label == kBackgroundLabel ? out.background : out.clips).push_back(std::move(c));
    } catch (const std::exception& e) {
      out.skipped.push_back(rec.file.string() + ": " + e.what());
      spdlog::warn("skipping {}: {}", rec.file.string(), e.what());
    }
  }
  return out;
}

}  // namespace startle::sound::data
