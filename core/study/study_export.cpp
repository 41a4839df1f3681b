#include "core/study/study_export.hpp"

#include <map>
#include <set>
#include <sstream>

#include "core/study/csv_table.hpp"

namespace startle::study {
namespace {

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

}  // namespace

std::string export_long_csv(const StudyStore& store, std::int64_t study_id) {
  if (!store.study(study_id)) throw StudyError(StudyError::Kind::not_found, "no study " + std::to_string(study_id));
  std::map<std::int64_t, Participant> by_id;
  for (auto& p : store.participants(study_id)) by_id.emplace(p.id, p);
  const auto rows = store.answers(study_id);
  std::map<std::pair<std::int64_t, std::string>, std::int64_t> latest;
  for (const auto& a : rows) latest[{a.participant_id, a.item_id}] = a.id;

  std::ostringstream out;
  out << "answer_id,participant,group,item,value,current,instrument_id,instrument_version,answered_at,completed\n";
  for (const auto& a : rows) {
    const auto& p = by_id.at(a.participant_id);
    out << a.id << ',' << a.participant_id << ',' << csv_escape(p.group) << ',' << csv_escape(a.item_id) << ','
        << number_text(a.value) << ',' << (latest[{a.participant_id, a.item_id}] == a.id ? 1 : 0) << ','
        << csv_escape(a.instrument_id) << ',' << csv_escape(a.instrument_version) << ',' << a.answered_at << ','
        << (p.completed_at ? 1 : 0) << '\n';
  }
  return out.str();
}

std::string export_wide_csv(const StudyResults& results) {
  std::ostringstream out;
  out << "participant,group";
  for (const auto& item : results.items.items) out << ',' << csv_escape(item);
  out << '\n';
  for (std::size_t r = 0; r < results.participants.size(); ++r) {
    out << results.participants[r].id << ',' << csv_escape(results.participants[r].group);
    for (const auto& v : results.items.values[r]) {
      out << ',';
      if (v) out << number_text(*v);
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace startle::study
