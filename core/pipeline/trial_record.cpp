#include "core/pipeline/trial_record.hpp"

#include <algorithm>
#include <cmath>

namespace startle::pipeline {
using nlohmann::json;
namespace {
constexpr double kDeg = 180.0 / M_PI;
}

std::vector<std::pair<std::string, double>> TrialRecord::ranked_classes() const {
  std::vector<std::pair<std::string, double>> out;
  for (std::size_t i = 0; i < class_names.size() && i < class_probabilities.size(); ++i)
    out.emplace_back(class_names[i], class_probabilities[i]);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

json to_json(const HumanMotion& m) {
  json frames = json::array();
  for (const auto& f : m.frames) frames.push_back(f);
  return {{"fear_class", m.fear_class}, {"seed", m.seed}, {"fps", m.fps},
          {"landmarks", {"l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist"}},
          {"frames", frames}};
}

json to_json(const robot::JointTrajectory& t) {
  return {{"joint_names", t.joint_names}, {"times_s", t.times_s}, {"angles", t.angles}};
}

json to_json(const DetectedObject& d) {
  return {{"label", d.label}, {"object", d.object}, {"confidence", d.confidence},
          {"box", {d.box.x, d.box.y, d.box.width, d.box.height}}};
}

json TrialRecord::to_json() const {
  json classes = json::array();
  for (const auto& [name, p] : ranked_classes()) classes.push_back({{"name", name}, {"p", p}});
  json views_j = json::array();
  for (const auto& v : views) {
    json dets = json::array();
    for (std::size_t i = 0; i < v.detections.size(); ++i) {
      auto d = pipeline::to_json(v.detections[i]);
      if (i < v.bearings_deg.size()) d["bearing_deg"] = v.bearings_deg[i];
      dets.push_back(d);
    }
    views_j.push_back({{"view", v.index}, {"view_azimuth_deg", v.view_azimuth_deg},
                       {"head_yaw_deg", v.head_yaw_rad * kDeg}, {"head_pitch_deg", v.head_pitch_rad * kDeg},
                       {"body_yaw_deg", v.body_yaw_rad * kDeg}, {"t_s", v.t_s}, {"hfov_deg", v.hfov_deg},
                       {"width", v.width}, {"height", v.height}, {"jpeg_bytes", v.jpeg ? v.jpeg->size() : 0},
                       {"detections", dets}});
  }
  json obs = json::array();
  for (const auto& o : observations)
    obs.push_back({{"object", o.object}, {"confidence", o.confidence}, {"distance", o.distance},
                   {"bearing_deg", std::isfinite(o.bearing_deg) ? json(o.bearing_deg) : json(nullptr)},
                   {"view", o.view}, {"detection", o.detection}});
  json pairs_j = json::array();
  for (const auto& p : pairs) pairs_j.push_back(fusion::to_json(p));

  json j = {{"id", id}, {"scenario", scenario}, {"source", source}, {"seed", seed}, {"state", state},
            {"onset", {{"t0_s", onset.t0_s}, {"azimuth_deg", onset.azimuth_deg}, {"elevation_deg", onset.elevation_deg},
                       {"confidence", onset.confidence}, {"level_dbfs", onset.level_dbfs}}},
            {"world_azimuth_deg", world_azimuth_deg},
            {"onset_head_yaw_deg", onset_head_yaw_rad * kDeg}, {"onset_body_yaw_deg", onset_body_yaw_rad * kDeg},
            {"classes", classes}, {"early_decision", early_decision}, {"fear_class", fear_class},
            {"views", views_j}, {"observations", obs}, {"pairs", pairs_j},
            {"sentence", sentence}, {"timings_ms", timings.to_json()}};
  if (true_azimuth_deg) j["true_azimuth_deg"] = *true_azimuth_deg;
  if (reaimed_from_deg) j["reaimed_from_deg"] = *reaimed_from_deg;
  if (clip) j["clip"] = {{"start_s", clip_start_s}, {"sample_rate", clip->sample_rate},
                         {"channels", clip->channel_count()}, {"duration_s", clip->duration_s()}};
  if (human_motion) j["human_motion"] = pipeline::to_json(*human_motion);
  if (joint_motion) {
    j["joint_motion"] = pipeline::to_json(*joint_motion);
    j["joint_motion"]["executed_times_s"] = executed_times_s;
  }
  j["turn_plan"] = {{"head_yaw_deg", turn_plan.target.head_yaw_rad * kDeg},
                    {"head_pitch_deg", turn_plan.target.head_pitch_rad * kDeg},
                    {"body_yaw_deg", turn_plan.target.body_yaw_rad * kDeg},
                    {"view_azimuths_deg", turn_plan.view_azimuths_deg}};
  if (verdict) {
    j["verdict"] = verdict->label();
    j["verdict_detail"] = fusion::to_json(*verdict);
  } else {
    j["verdict"] = nullptr;
  }
  if (speech) j["speech"] = {{"text", speech->text}, {"wav", speech->wav.string()}, {"duration_s", speech->duration_s}};
  if (!expected_verdict.empty()) j["expected_verdict"] = expected_verdict;
  if (state == "aborted") j["abort"] = {{"reason", abort_reason}, {"stage", abort_stage}};
  return j;
}

}  // namespace startle::pipeline
