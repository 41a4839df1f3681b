#include "core/study/study_results.hpp"

#include <map>

namespace startle::study {

std::vector<Descriptives> StudyResults::describe_item(std::size_t item) const {
  std::vector<Descriptives> out;
  for (const auto& g : study.definition.groups) out.push_back(describe(item_values(items, item, g)));
  return out;
}

StudyResults study_results(const StudyStore& store, std::int64_t study_id, bool completed_only, std::optional<std::size_t> video) {
  auto st = store.study(study_id);
  if (!st) throw StudyError(StudyError::Kind::not_found, "no study " + std::to_string(study_id));
  const bool per_video = st->definition.options.ratings == RatingMode::per_video;
  if (video && !per_video) throw StudyError(StudyError::Kind::invalid, "this study rates once after all videos: results are not split by video");
  if (video && *video >= st->definition.videos.size())
    throw StudyError(StudyError::Kind::invalid, "no video " + std::to_string(*video) + " in this study");
  StudyResults r;
  r.study = std::move(*st);
  r.video = video;
  const auto& ins = r.study.instrument;
  r.items.items = ins.item_ids();
  for (const auto& sub : ins.subscales) r.subscale_scores.items.push_back(sub.id);

  AnswerMatrix all_answers;
  for (auto& p : store.participants(study_id)) {
    if (completed_only && !p.completed_at) continue;
    // Per item: the answer (rated once or for the chosen video), else the mean over videos.
    std::map<std::string, std::pair<double, int>> sums;
    for (const auto& a : store.current_answers(p.id)) {
      if (video && a.video != video) continue;
      auto& [sum, n] = sums[a.item_id];
      sum += a.value;
      ++n;
    }
    std::map<std::string, double> latest;
    for (const auto& [item, sum_n] : sums) latest[item] = sum_n.first / sum_n.second;
    std::vector<std::optional<double>> row;
    for (const auto& id : r.items.items) {
      auto it = latest.find(id);
      row.push_back(it == latest.end() ? std::nullopt : std::optional<double>(it->second));
    }
    r.items.group_of_row.push_back(p.group);
    r.items.values.push_back(row);
    all_answers.push_back(std::move(row));
    r.watched.push_back(store.watched(p.id));
    r.participants.push_back(std::move(p));
  }
  r.subscale_scores.group_of_row = r.items.group_of_row;
  r.subscale_scores.values.assign(r.participants.size(), {});

  for (const auto& sub : ins.subscales) {
    SubscaleResult s;
    s.id = sub.id;
    s.name = sub.name;
    const auto scale_items = ins.subscale_items(sub.id);
    AnswerMatrix columns(all_answers.size());
    for (const auto& si : scale_items) {
      s.items.push_back(si.name);
      std::size_t index = 0;
      while (r.items.items[index] != si.name) ++index;
      for (std::size_t p = 0; p < all_answers.size(); ++p) columns[p].push_back(all_answers[p][index]);
    }
    s.alpha = cronbach_alpha(scale_items, columns);
    const auto scores = subscale_scores(scale_items, columns);
    for (std::size_t p = 0; p < scores.size(); ++p) r.subscale_scores.values[p].push_back(scores[p]);
    r.subscales.push_back(std::move(s));
  }
  return r;
}

}  // namespace startle::study
