#include "core/study/study_export.hpp"

#include <algorithm>
#include <map>
#include <tuple>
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

// 1-based, as the participant saw it.
std::size_t video_position(const Participant& p, std::size_t video_count, std::size_t video) {
  const auto order = video_order_of(p, video_count);
  return static_cast<std::size_t>(std::find(order.begin(), order.end(), video) - order.begin()) + 1;
}

}  // namespace

std::string export_long_csv(const StudyStore& store, std::int64_t study_id) {
  const auto study = store.study(study_id);
  if (!study) throw StudyError(StudyError::Kind::not_found, "no study " + std::to_string(study_id));
  const auto& videos = study->definition.videos;
  std::map<std::int64_t, Participant> by_id;
  std::map<std::int64_t, std::map<std::size_t, std::string>> watched;
  for (auto& p : store.participants(study_id)) {
    watched[p.id] = store.watched(p.id);
    by_id.emplace(p.id, p);
  }
  const auto rows = store.answers(study_id);
  using Key = std::tuple<std::int64_t, std::string, std::optional<std::size_t>>;
  std::map<Key, std::int64_t> latest;
  for (const auto& a : rows) latest[{a.participant_id, a.item_id, a.video}] = a.id;

  std::ostringstream out;
  out << "answer_id,participant,group,item,value,current,instrument_id,instrument_version,answered_at,completed,"
         "video_index,video_id,video_position,video_watched_at\n";
  for (const auto& a : rows) {
    const auto& p = by_id.at(a.participant_id);
    out << a.id << ',' << a.participant_id << ',' << csv_escape(p.group) << ',' << csv_escape(a.item_id) << ','
        << number_text(a.value) << ',' << (latest[{a.participant_id, a.item_id, a.video}] == a.id ? 1 : 0) << ','
        << csv_escape(a.instrument_id) << ',' << csv_escape(a.instrument_version) << ',' << a.answered_at << ','
        << (p.completed_at ? 1 : 0) << ',';
    if (a.video && *a.video < videos.size()) {
      const auto& seen = watched[p.id];
      const auto it = seen.find(*a.video);
      out << *a.video << ',' << csv_escape(study_video_id(videos[*a.video])) << ',' << video_position(p, videos.size(), *a.video) << ','
          << (it == seen.end() ? "" : it->second);
    } else {
      out << ",,,";
    }
    out << '\n';
  }
  return out.str();
}

std::string export_wide_csv(const StudyResults& results) {
  const auto& videos = results.study.definition.videos;
  const auto video = results.video;
  std::ostringstream out;
  out << "participant,group";
  if (video) out << ",video_id,video_position,watched";
  for (const auto& item : results.items.items) out << ',' << csv_escape(item);
  out << '\n';
  for (std::size_t r = 0; r < results.participants.size(); ++r) {
    const auto& p = results.participants[r];
    out << p.id << ',' << csv_escape(p.group);
    if (video)
      out << ',' << csv_escape(study_video_id(videos.at(*video))) << ',' << video_position(p, videos.size(), *video) << ','
          << (results.watched[r].count(*video) ? 1 : 0);
    for (const auto& v : results.items.values[r]) {
      out << ',';
      if (v) out << number_text(*v);
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace startle::study
