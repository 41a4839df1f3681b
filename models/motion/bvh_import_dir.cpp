#include "models/motion/bvh_import_dir.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <set>

#include "core/study/csv_table.hpp"

namespace startle::motion {
namespace {

namespace fs = std::filesystem;

struct Label {
  std::string label, actor;
};

// Rows keyed by their `file` cell as written (a path relative to the data folder) and, for
// CSVs that list bare file names or were made for a differently nested copy, by file name when
// that is unambiguous.
struct LabelIndex {
  std::map<std::string, Label> by_path;
  std::map<std::string, std::optional<Label>> by_name;  // nullopt: two rows share the name

  const Label* find(const std::string& relative) const {
    if (auto it = by_path.find(relative); it != by_path.end()) return &it->second;
    auto it = by_name.find(fs::path(relative).filename().string());
    return it != by_name.end() && it->second ? &*it->second : nullptr;
  }
};

LabelIndex read_labels(const fs::path& csv) {
  const study::CsvTable t = study::read_csv(csv);
  const auto file_col = t.column("file"), label_col = t.column("label"), actor_col = t.column("actor");
  if (!file_col || !label_col) throw MotionDataError(csv.string(), "needs the columns 'file' and 'label'");
  LabelIndex index;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const std::string& file = row[*file_col];
    const Label label{row[*label_col], actor_col ? row[*actor_col] : std::string()};
    if (file.empty()) throw MotionDataError(csv.string() + ":" + std::to_string(t.row_lines[r]), "empty 'file' cell");
    const std::string key = fs::path(file).generic_string();
    if (!index.by_path.emplace(key, label).second)
      throw MotionDataError(csv.string() + ":" + std::to_string(t.row_lines[r]), "'" + file + "' is listed twice");
    const std::string name = fs::path(file).filename().string();
    auto [it, fresh] = index.by_name.emplace(name, label);
    if (!fresh) it->second.reset();
  }
  return index;
}

bool is_bvh(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".bvh";
}

}  // namespace

BvhDirImport import_bvh_dir(const fs::path& dir, const BvhDirOptions& options) {
  if (!fs::is_directory(dir)) throw MotionDataError(dir.string(), "not a directory");
  std::optional<LabelIndex> labels;
  if (!options.metadata.empty()) labels = read_labels(options.metadata);

  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied))
    if (e.is_regular_file() && is_bvh(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw MotionDataError(dir.string(), "no *.bvh files (searched recursively)");

  BvhDirImport out;
  std::map<std::string, std::string> ids;  // id → relative path, to refuse a silent overwrite
  for (const auto& file : files) {
    const std::string relative = fs::relative(file, dir).generic_string();
    BvhImportOptions o = options.clip;
    o.fear_class = options.fear_class;
    std::string source_label;
    if (labels) {
      const Label* l = labels->find(relative);
      if (!l) {
        out.skipped.push_back({relative, "not listed in " + options.metadata.filename().string()});
        continue;
      }
      if (o.fear_class.empty()) o.fear_class = l->label;
      o.subject = l->actor.empty() ? "unknown" : l->actor;
      source_label = " label=" + l->label;
    }
    MotionClip clip = import_bvh(file, o);
    clip.source = "bvh:" + relative + source_label;
    if (auto [it, fresh] = ids.emplace(clip.id, relative); !fresh)
      throw MotionDataError(file.string(), "clip id '" + clip.id + "' is also the id of " + it->second +
                                               " (ids are file stems and must be unique)");
    out.clips.push_back(std::move(clip));
  }
  return out;
}

}  // namespace startle::motion
