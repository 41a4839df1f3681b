#include "models/motion/fear_labels.hpp"

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/study/csv_table.hpp"

namespace startle::motion {
namespace {

std::string fixed(double v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << v;
  return s.str();
}

}  // namespace

void write_fear_labels(const std::filesystem::path& file, const std::vector<FearLabelRow>& rows) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw MotionDataError(file.string(), "cannot write");
  out << "clip,subject,fear_class,rule,onset_s,peak_s,left_wrist_x,left_wrist_u,left_wrist_f,right_wrist_x,"
         "right_wrist_u,right_wrist_f,left_moved,right_moved\n";
  for (const auto& r : rows) {
    const auto& v = r.verdict;
    out << study::csv_escape(r.clip) << ',' << study::csv_escape(r.subject) << ',' << v.fear_class << ','
        << study::csv_escape(v.rule) << ',' << fixed(v.onset_s) << ',' << fixed(v.peak_s);
    for (const Eigen::Vector3d* p : {&v.left_wrist, &v.right_wrist})
      for (int i = 0; i < 3; ++i) out << ',' << fixed((*p)(i));
    out << ',' << fixed(v.left_moved) << ',' << fixed(v.right_moved) << '\n';
  }
  if (!out.flush()) throw MotionDataError(file.string(), "write failed");
}

std::map<std::string, std::string> read_fear_labels(const std::filesystem::path& file,
                                                    const std::vector<std::string>& known_classes) {
  study::CsvTable table;
  try {
    table = study::read_csv(file);
  } catch (const std::exception& e) {
    throw MotionDataError(file.string(), e.what());
  }
  const auto clip_col = table.column("clip"), class_col = table.column("fear_class");
  if (!clip_col || !class_col) throw MotionDataError(file.string() + ":1", "needs the columns 'clip' and 'fear_class'");
  std::map<std::string, std::string> labels;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const std::string where = file.string() + ":" + std::to_string(table.row_lines[i]);
    const std::string& clip = table.rows[i][*clip_col];
    const std::string& fear_class = table.rows[i][*class_col];
    if (clip.empty()) throw MotionDataError(where, "empty clip id");
    if (!fear_class.empty() && std::find(known_classes.begin(), known_classes.end(), fear_class) == known_classes.end())
      throw MotionDataError(where, "unknown fear class '" + fear_class + "' (see motion.classes)");
    if (!labels.emplace(clip, fear_class).second) throw MotionDataError(where, "clip '" + clip + "' is listed twice");
  }
  return labels;
}

std::vector<MotionClip> apply_fear_labels(const std::vector<MotionClip>& clips,
                                          const std::map<std::string, std::string>& labels,
                                          const std::string& labels_origin) {
  std::vector<MotionClip> out;
  for (const auto& c : clips) {
    const auto it = labels.find(c.id);
    if (it == labels.end()) throw MotionDataError(labels_origin, "has no row for clip '" + c.id + "'");
    if (it->second.empty()) continue;
    MotionClip labelled = c;
    labelled.fear_class = it->second;
    out.push_back(std::move(labelled));
  }
  return out;
}

}  // namespace startle::motion
