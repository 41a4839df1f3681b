#include "models/detector/labelled_classes.hpp"

#include <algorithm>
#include <sstream>

#include "core/study/csv_table.hpp"
#include "models/detector/detector.hpp"

namespace startle::detector {

const std::set<std::string>& LabelledClasses::of(const std::filesystem::path& image) const {
  const auto it = by_image.find(image.filename().string());
  if (it == by_image.end()) throw DetectorError(file.string() + ": no row for image " + image.filename().string());
  return it->second;
}

LabelledClasses read_labelled_classes(const std::filesystem::path& metadata_csv, const std::vector<std::string>& known) {
  const std::string where = metadata_csv.string();
  study::CsvTable table;
  try {
    table = study::read_csv(metadata_csv);
  } catch (const std::exception& e) {
    throw DetectorError(where + ": " + e.what());
  }
  const auto file_col = table.column("file"), classes_col = table.column("labelled_classes");
  if (!file_col || !classes_col) throw DetectorError(where + ": needs the columns 'file' and 'labelled_classes'");
  LabelledClasses out;
  out.file = metadata_csv;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const std::string at = where + ":" + std::to_string(table.row_lines[r]);
    const std::string name = std::filesystem::path(table.rows[r][*file_col]).filename().string();
    const std::string& cell = table.rows[r][*classes_col];
    if (name.empty()) throw DetectorError(at + ": empty 'file'");
    if (cell.empty()) throw DetectorError(at + ": empty 'labelled_classes' for " + name);
    std::set<std::string> classes;
    std::stringstream parts(cell);
    std::string c;
    while (std::getline(parts, c, '+')) {
      if (std::find(known.begin(), known.end(), c) == known.end())
        throw DetectorError(at + ": labelled class '" + c + "' is not one of the label classes");
      classes.insert(c);
    }
    if (!out.by_image.emplace(name, std::move(classes)).second) throw DetectorError(at + ": a second row for " + name);
  }
  return out;
}

}  // namespace startle::detector
