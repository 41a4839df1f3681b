#include "core/fusion/source_scorer.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace startle::fusion {
using nlohmann::json;

SourceScorer::SourceScorer(RelationTable table, ScorerParams params) : table_(std::move(table)), params_(params) {
  if (!(params_.min_score >= 0 && params_.min_score <= 1)) throw FusionError("min_score must be in [0, 1]");
  if (!(params_.min_confidence >= 0 && params_.min_confidence <= 1)) throw FusionError("min_confidence must be in [0, 1]");
  if (!(params_.min_sound_probability >= 0 && params_.min_sound_probability <= 1))
    throw FusionError("min_sound_probability must be in [0, 1]");
  if (!(params_.top_sound_min_probability >= 0 && params_.top_sound_min_probability <= 1))
    throw FusionError("top_sound_min_probability must be in [0, 1]");
}

namespace {
double clamp01(double v) { return std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0; }
}  // namespace

ScoreResult SourceScorer::score(const std::vector<SoundHypothesis>& sounds,
                                const std::vector<ObjectObservation>& observations) const {
  // Instance names: "human" when there is one human, "human_1", "human_2" when several.
  std::map<std::string, int> per_class, seen;
  for (const auto& o : observations)
    if (table_.knows_object(o.object) && o.confidence >= params_.min_confidence) ++per_class[o.object];

  // The most likely sound class (the first of equals): it may win from a lower probability.
  std::string top_sound;
  double top_p = -1;
  for (const auto& s : sounds)
    if (clamp01(s.probability) > top_p) top_p = clamp01(s.probability), top_sound = s.sound;

  ScoreResult result;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const auto& o = observations[i];
    if (!table_.knows_object(o.object) || o.confidence < params_.min_confidence) continue;
    const int n = ++seen[o.object];
    const std::string instance = per_class[o.object] > 1 ? o.object + "_" + std::to_string(n) : o.object;
    for (const auto& s : sounds) {
      if (!table_.related(o.object, s.sound)) continue;
      PairScore p;
      p.sound = s.sound;
      p.object = o.object;
      p.instance = instance;
      p.sound_probability = clamp01(s.probability);
      p.confidence = clamp01(o.confidence);
      p.distance = std::isfinite(o.distance) ? std::clamp(o.distance, 0.0, 1.0) : 1.0;
      p.score = p.sound_probability * p.confidence * (1.0 - p.distance);
      p.sound_sure = p.sound_probability >= params_.min_sound_probability ||
                     (p.sound == top_sound && p.sound_probability >= params_.top_sound_min_probability);
      p.observation = static_cast<int>(i);
      result.pairs.push_back(std::move(p));
    }
  }
  double total = 0;
  for (const auto& p : result.pairs) total += p.score;
  for (auto& p : result.pairs) p.share = total > 0 ? p.score / total : 0.0;
  std::stable_sort(result.pairs.begin(), result.pairs.end(),
                   [](const PairScore& a, const PairScore& b) { return a.score > b.score; });

  Verdict& v = result.verdict;
  const auto best = std::find_if(result.pairs.begin(), result.pairs.end(), [](const PairScore& p) { return p.sound_sure; });
  if (result.pairs.empty()) {
    v.reason = "nothing valid in view";
  } else if (best == result.pairs.end()) {
    // No sure pair. If the most likely sound itself is sure, its source is simply not in view
    // (an out-of-view bark while a person is visible); only otherwise is the sound unsure.
    const bool top_sure = top_p >= params_.min_sound_probability || top_p >= params_.top_sound_min_probability;
    v.reason = top_sure ? "nothing valid in view" : "sound unsure";
  } else if (best->score < params_.min_score || best->score <= 0) {
    v.reason = "best score below threshold";
    v.score = best->score;
  } else {
    v.in_view = true;
    v.object = best->object;
    v.instance = best->instance;
    v.sound = best->sound;
    v.score = best->score;
  }
  return result;
}

json pie_slices(const std::vector<PairScore>& pairs, double others_share) {
  json slices = json::array();
  double others = 0;
  json others_members = json::array();
  for (const auto& p : pairs) {
    const std::string label = p.instance + " / " + p.sound;
    if (p.share < others_share) {
      others += p.score;
      others_members.push_back(label);
    } else {
      slices.push_back({{"label", label}, {"score", p.score}, {"share", p.share}});
    }
  }
  if (!others_members.empty()) {
    double total = 0;
    for (const auto& p : pairs) total += p.score;
    slices.push_back({{"label", "others"}, {"score", others}, {"share", total > 0 ? others / total : 0.0},
                      {"members", others_members}});
  }
  return slices;
}

json to_json(const PairScore& p) {
  return {{"sound", p.sound},           {"object", p.object},         {"instance", p.instance},
          {"sound_probability", p.sound_probability}, {"confidence", p.confidence}, {"distance", p.distance},
          {"score", p.score},           {"share", p.share},           {"observation", p.observation},
          {"sound_sure", p.sound_sure}};
}

json to_json(const Verdict& v) {
  json j = {{"verdict", v.label()}, {"in_view", v.in_view}, {"score", v.score}};
  if (v.in_view) {
    j["object"] = v.object;
    j["instance"] = v.instance;
    j["sound"] = v.sound;
  } else {
    j["reason"] = v.reason;
  }
  return j;
}

}  // namespace startle::fusion
