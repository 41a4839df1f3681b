#include "server/events/event_json.hpp"

#include <algorithm>

#include "core/pipeline/trial_record.hpp"

namespace startle::server {
using nlohmann::json;
namespace payload = pipeline::payload;

namespace {
constexpr double kDeg = 180.0 / M_PI;

json class_list(const std::vector<std::string>& names, const std::vector<float>& p) {
  std::vector<std::pair<std::string, double>> v;
  for (std::size_t i = 0; i < names.size() && i < p.size(); ++i) v.emplace_back(names[i], p[i]);
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  json out = json::array();
  for (const auto& [n, q] : v) out.push_back({{"name", n}, {"p", q}});
  return out;
}

struct ToJson {
  json operator()(const std::monostate&) const { return json::object(); }
  json operator()(const payload::State& s) const { return {{"state", s.state}, {"armed", s.armed}, {"robot", s.robot}}; }
  json operator()(const payload::TrialStarted& s) const {
    return {{"scenario", s.scenario}, {"source", s.source}, {"seed", s.seed}, {"robot", s.robot},
            {"expected_verdict", s.expected_verdict}};
  }
  json operator()(const payload::SoundOnset& s) const {
    json d = {{"t0_s", s.sound.t0_s}, {"azimuth_deg", s.sound.azimuth_deg}, {"elevation_deg", s.sound.elevation_deg},
              {"confidence", s.sound.confidence}, {"level_dbfs", s.sound.level_dbfs}, {"ignored", s.ignored}};
    if (s.world_azimuth_deg) d["world_azimuth_deg"] = *s.world_azimuth_deg;
    if (s.true_azimuth_deg) d["true_azimuth_deg"] = *s.true_azimuth_deg;
    if (s.queued) d["queued"] = true;
    if (s.ignored) d["reason"] = s.reason;
    return d;
  }
  json operator()(const payload::SoundDirection& s) const {
    return {{"azimuth_deg", s.azimuth_deg}, {"elevation_deg", s.elevation_deg}, {"confidence", s.confidence},
            {"world_azimuth_deg", s.world_azimuth_deg}, {"reaimed_from_deg", s.reaimed_from_deg}};
  }
  json operator()(const payload::MotionPlanned& m) const {
    return {{"fear_class", m.fear_class}, {"seed", m.seed},
            {"turn", {{"head_yaw_deg", m.turn.head_yaw_rad * kDeg}, {"head_pitch_deg", m.turn.head_pitch_rad * kDeg},
                      {"body_yaw_deg", m.turn.body_yaw_rad * kDeg}}},
            {"human", pipeline::to_json(m.human)}, {"joints", pipeline::to_json(m.joints)}};
  }
  json operator()(const payload::Frame& f) const {
    json d = {{"view", f.view}, {"head_yaw_deg", f.head_yaw_deg}, {"head_pitch_deg", f.head_pitch_deg},
              {"body_yaw_deg", f.body_yaw_deg}, {"width", f.width}, {"height", f.height}, {"t_s", f.t_s}};
    if (f.live) d["live"] = true;
    else d["view_azimuth_deg"] = f.view_azimuth_deg;
    return d;
  }
  json operator()(const payload::Detections& d) const {
    json boxes = json::array();
    for (const auto& b : d.boxes) {
      auto j = pipeline::to_json(b.detection);
      j["bearing_deg"] = b.bearing_deg;
      j["distance"] = b.distance;
      boxes.push_back(std::move(j));
    }
    return {{"view", d.view}, {"width", d.width}, {"height", d.height}, {"boxes", boxes}, {"detection_ms", d.detection_ms}};
  }
  json operator()(const payload::SoundClasses& s) const {
    json d = {{"classes", class_list(s.names, s.probabilities)}, {"clip_start_s", s.clip_start_s},
              {"clip_duration_s", s.clip_duration_s}, {"classification_ms", s.classification_ms},
              {"early", s.early}, {"clips_classified", s.clips_classified}};
    if (!s.clip_path.empty()) d["clip_path"] = s.clip_path;
    return d;
  }
  json operator()(const payload::Scores& s) const {
    json pairs = json::array();
    for (const auto& p : s.pairs) pairs.push_back(fusion::to_json(p));
    return {{"pairs", pairs}, {"pie", fusion::pie_slices(s.pairs, s.others_share)}};
  }
  json operator()(const payload::Verdict& v) const {
    auto d = fusion::to_json(v.verdict);
    d["sentence"] = v.sentence;
    if (!v.expected_verdict.empty()) d["expected_verdict"] = v.expected_verdict;
    return d;
  }
  json operator()(const payload::Speech& s) const { return {{"text", s.text}, {"wav", s.wav}, {"duration_s", s.duration_s}}; }
  json operator()(const payload::Timings& t) const { return t.timings.to_json(); }
  json operator()(const payload::TrialDone& d) const {
    json j = {{"verdict", d.verdict}, {"sentence", d.sentence}, {"timings_ms", d.timings.to_json()}};
    if (!d.expected_verdict.empty()) j["expected_verdict"] = d.expected_verdict;
    return j;
  }
  json operator()(const payload::TrialAborted& a) const { return {{"reason", a.reason}, {"stage", a.stage}}; }
  json operator()(const payload::Joints& j) const { return {{"t_s", j.t_s}, {"angles", j.angles}}; }
  json operator()(const payload::AudioLevel& a) const {
    const auto& l = a.level;
    json d = {{"t_s", l.t_s}, {"duration_s", l.duration_s}, {"rms_dbfs", l.rms_dbfs}, {"peak_dbfs", l.peak_dbfs}};
    if (!l.rms_dbfs.empty()) d["level_dbfs"] = *std::max_element(l.rms_dbfs.begin(), l.rms_dbfs.end());
    if (!l.peak_dbfs.empty()) d["peak_max_dbfs"] = *std::max_element(l.peak_dbfs.begin(), l.peak_dbfs.end());
    return d;
  }
};

}  // namespace

json event_data(const pipeline::TrialEvent& e) { return std::visit(ToJson{}, e.payload); }

}  // namespace startle::server
