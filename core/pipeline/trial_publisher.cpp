#include "core/pipeline/trial_publisher.hpp"

#include <algorithm>

#include "core/vision/angular_distance.hpp"

namespace startle::pipeline {
using nlohmann::json;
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
}  // namespace

void TrialPublisher::publish(const char* type, const std::string& trial, double t, json data,
                             std::shared_ptr<const std::vector<std::uint8_t>> jpeg) {
  auto e = make_event(type, trial, t, std::move(data));
  e.jpeg = std::move(jpeg);
  bus_.publish(std::move(e));
}

void TrialPublisher::state(const std::string& trial, const char* state, bool armed, const std::string& robot_kind) {
  publish(event::kState, trial, 0.0, {{"state", state}, {"armed", armed}, {"robot", robot_kind}});
}

void TrialPublisher::trial_started(const TrialRecord& rec, double t, const std::string& robot_kind) {
  publish(event::kTrialStarted, rec.id, t,
          {{"scenario", rec.scenario}, {"source", rec.source}, {"seed", rec.seed}, {"robot", robot_kind},
           {"expected_verdict", rec.expected_verdict}});
}

void TrialPublisher::loud_sound(const TrialRecord& rec) {
  json d = {{"t0_s", rec.onset.t0_s}, {"azimuth_deg", rec.onset.azimuth_deg}, {"world_azimuth_deg", rec.world_azimuth_deg},
            {"elevation_deg", rec.onset.elevation_deg}, {"confidence", rec.onset.confidence},
            {"level_dbfs", rec.onset.level_dbfs}, {"ignored", false}};
  if (rec.true_azimuth_deg) d["true_azimuth_deg"] = *rec.true_azimuth_deg;
  publish(event::kLoudSound, rec.id, 0.0, std::move(d));
}

void TrialPublisher::other_sound(const LoudSound& s, const std::string& trial, double t, const std::string& reason, bool queued) {
  json d = {{"t0_s", s.t0_s}, {"azimuth_deg", s.azimuth_deg}, {"elevation_deg", s.elevation_deg},
            {"confidence", s.confidence}, {"level_dbfs", s.level_dbfs}, {"ignored", !queued}};
  if (queued) d["queued"] = true;
  else d["reason"] = reason;
  publish(event::kLoudSound, trial, t, std::move(d));
}

void TrialPublisher::motion_planned(const TrialRecord& rec, const ArmReaction& arms, double t) {
  const auto& turn = rec.turn_plan.target;
  publish(event::kMotionPlanned, rec.id, t,
          {{"fear_class", arms.fear_class}, {"seed", rec.seed},
           {"turn", {{"head_yaw_deg", turn.head_yaw_rad * kDeg}, {"head_pitch_deg", turn.head_pitch_rad * kDeg},
                     {"body_yaw_deg", turn.body_yaw_rad * kDeg}}},
           {"human", to_json(arms.human)}, {"joints", to_json(arms.joints)}});
}

void TrialPublisher::frame(const std::string& trial, const ViewRecord& v, double t) {
  publish(event::kFrame, trial, t,
          {{"view", v.index}, {"view_azimuth_deg", v.view_azimuth_deg}, {"head_yaw_deg", v.head_yaw_rad * kDeg},
           {"head_pitch_deg", v.head_pitch_rad * kDeg}, {"body_yaw_deg", v.body_yaw_rad * kDeg},
           {"width", v.width}, {"height", v.height}, {"t_s", v.t_s}},
          v.jpeg);
}

void TrialPublisher::detections(const TrialRecord& rec, const ViewRecord& view, double detection_ms, double t) {
  json boxes = json::array();
  for (std::size_t i = 0; i < view.detections.size() && i < view.bearings_deg.size(); ++i) {
    auto b = to_json(view.detections[i]);
    b["bearing_deg"] = view.bearings_deg[i];
    b["distance"] = vision::normalised_angular_distance(view.bearings_deg[i], rec.world_azimuth_deg, distance_scale_deg_);
    boxes.push_back(std::move(b));
  }
  publish(event::kDetections, rec.id, t,
          {{"view", view.index}, {"width", view.width}, {"height", view.height}, {"boxes", boxes},
           {"detection_ms", detection_ms}});
}

void TrialPublisher::sound_classes(const std::string& trial, const Heard& h, const std::string& clip_path, double t) {
  json d = {{"classes", class_list(h.class_names, h.probabilities)}, {"clip_start_s", h.clip.clip_start_s},
            {"clip_duration_s", h.clip.clip.duration_s()}, {"classification_ms", h.classification_ms},
            {"early", h.early}, {"clips_classified", h.clips_classified}};
  if (!clip_path.empty()) d["clip_path"] = clip_path;
  publish(event::kSoundClasses, trial, t, std::move(d));
}

void TrialPublisher::scores_and_verdict(const TrialRecord& rec, double t) {
  json pairs = json::array();
  for (const auto& p : rec.pairs) pairs.push_back(fusion::to_json(p));
  publish(event::kScores, rec.id, t, {{"pairs", pairs}, {"pie", fusion::pie_slices(rec.pairs, others_share_)}});
  auto v = fusion::to_json(*rec.verdict);
  v["sentence"] = rec.sentence;
  if (!rec.expected_verdict.empty()) v["expected_verdict"] = rec.expected_verdict;
  publish(event::kVerdict, rec.id, t, std::move(v));
}

void TrialPublisher::speech(const std::string& trial, const robot::Speech& s, double t) {
  publish(event::kSpeech, trial, t, {{"text", s.text}, {"wav", s.wav.string()}, {"duration_s", s.duration_s}});
}

void TrialPublisher::ended(const TrialRecord& rec, double t) {
  publish(event::kTimings, rec.id, t, rec.timings.to_json());
  if (rec.state == "aborted") {
    publish(event::kTrialAborted, rec.id, t, {{"reason", rec.abort_reason}, {"stage", rec.abort_stage}});
    return;
  }
  json d = {{"verdict", rec.verdict ? rec.verdict->label() : ""}, {"sentence", rec.sentence},
            {"timings_ms", rec.timings.to_json()}};
  if (!rec.expected_verdict.empty()) d["expected_verdict"] = rec.expected_verdict;
  publish(event::kTrialDone, rec.id, t, std::move(d));
}

void TrialPublisher::not_started(const TrialRecord& rec) {
  publish(event::kTrialAborted, rec.id, 0.0, {{"reason", rec.abort_reason}, {"stage", rec.abort_stage}});
}

void TrialPublisher::joints(const std::string& trial, const robot::JointState& s, double t) {
  publish(event::kJoints, trial, t, {{"t_s", s.t_s}, {"angles", s.angles}});
}

void TrialPublisher::audio_level(const audio::AudioLevel& l) {
  if (l.rms_dbfs.empty() || l.peak_dbfs.empty()) return;
  publish(event::kAudioLevel, "", l.t_s,
          {{"t_s", l.t_s}, {"duration_s", l.duration_s}, {"rms_dbfs", l.rms_dbfs}, {"peak_dbfs", l.peak_dbfs},
           {"level_dbfs", *std::max_element(l.rms_dbfs.begin(), l.rms_dbfs.end())},
           {"peak_max_dbfs", *std::max_element(l.peak_dbfs.begin(), l.peak_dbfs.end())}});
}

}  // namespace startle::pipeline
