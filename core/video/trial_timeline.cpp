#include "core/video/trial_timeline.hpp"

#include <algorithm>
#include <cmath>

#include "core/video/video_error.hpp"

namespace startle::video {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

double num(const json& j, const char* key, double def = 0) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : def;
}
std::string str(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}
bool finite_time(double t) { return std::isfinite(t) && std::fabs(t) < 1e6; }
// Stored numbers are untrusted: anything non-finite or absurd falls back to `def`.
double bounded(const json& j, const char* key, double def, double limit) {
  const double v = num(j, key, def);
  return std::isfinite(v) && std::fabs(v) <= limit ? v : def;
}

}  // namespace

double TrialTimeline::yaw_deg_at(double t) const {
  auto yaw_of = [](const JointSample& s) {
    double y = 0;
    if (auto it = s.angles.find("HeadYaw"); it != s.angles.end()) y += it->second;
    if (auto it = s.angles.find("BodyYaw"); it != s.angles.end()) y += it->second;
    return y * kDegPerRad;
  };
  if (joints.empty()) return onset_yaw_deg;
  if (t <= joints.front().t) return yaw_of(joints.front());
  if (t >= joints.back().t) return yaw_of(joints.back());
  auto hi = std::upper_bound(joints.begin(), joints.end(), t, [](double v, const JointSample& s) { return v < s.t; });
  auto lo = hi - 1;
  const double a = (t - lo->t) / std::max(1e-9, hi->t - lo->t);
  return yaw_of(*lo) + a * (yaw_of(*hi) - yaw_of(*lo));
}

std::map<std::string, double> TrialTimeline::angles_at(double t) const {
  if (joints.empty()) return {};
  if (t <= joints.front().t) return joints.front().angles;
  if (t >= joints.back().t) return joints.back().angles;
  auto hi = std::upper_bound(joints.begin(), joints.end(), t, [](double v, const JointSample& s) { return v < s.t; });
  auto lo = hi - 1;
  const double a = (t - lo->t) / std::max(1e-9, hi->t - lo->t);
  std::map<std::string, double> out = lo->angles;
  for (auto& [name, v] : out)
    if (auto it = hi->angles.find(name); it != hi->angles.end()) v += a * (it->second - v);
  return out;
}

TrialTimeline timeline_from_stored(const json& trial, const std::vector<store::MediaInfo>& media) {
  TrialTimeline tl;
  tl.id = str(trial, "id");
  tl.scenario = str(trial, "scenario");
  const std::string status = str(trial, "status");
  if (status != store::kDone)
    throw VideoError("trial " + tl.id + " is " + (status.empty() ? "of unknown status" : "'" + status + "'") +
                     ": only completed trials have a video");
  if (!trial.contains("events") || !trial["events"].is_array()) throw VideoError("trial " + tl.id + " has no events");

  std::map<std::string, fs::path> files;
  for (const auto& m : media) {
    files[m.name] = m.path;
    if (m.kind == "clip" && tl.clip_wav.empty()) tl.clip_wav = m.path;
  }

  bool have_onset = false, have_done = false;
  double speech_t = -1;
  std::map<int, TimelineView> views;
  for (const auto& e : trial["events"]) {
    const std::string type = str(e, "type");
    const double t = num(e, "t");
    const json& d = e.contains("data") ? e["data"] : json::object();
    if (!finite_time(t)) continue;
    if (type == "trial_started") {
      tl.source = str(d, "source");
      if (tl.scenario.empty()) tl.scenario = str(d, "scenario");  // the row may predate trial_started
    } else if (type == "loud_sound" && !(d.contains("ignored") && d["ignored"] == true) && !have_onset) {
      have_onset = true;
      tl.onset_robot_s = bounded(d, "t0_s", 0, 1e12);
      tl.azimuth_deg = bounded(d, "world_azimuth_deg", bounded(d, "azimuth_deg", 0, 720), 720);
    } else if (type == "sound_direction" && have_onset) {  // the turn was re-aimed: the sound came from here
      tl.azimuth_deg = bounded(d, "world_azimuth_deg", tl.azimuth_deg, 720);
    } else if (type == "joints" && d.contains("angles") && d["angles"].is_object()) {
      JointSample s;
      s.t = t;
      for (auto it = d["angles"].begin(); it != d["angles"].end(); ++it)
        if (it.value().is_number() && std::isfinite(it.value().get<double>()) && std::fabs(it.value().get<double>()) < 20)
          s.angles[it.key()] = it.value().get<double>();
      tl.joints.push_back(std::move(s));
    } else if (type == "frame") {
      const int v = static_cast<int>(bounded(d, "view", static_cast<double>(views.size()), 16));
      auto& view = views[v];
      view.index = v;
      // The capture's robot time is more precise than the publish time.
      view.captured_t = d.contains("t_s") && have_onset ? bounded(d, "t_s", 0, 1e12) - tl.onset_robot_s : t;
      if (!finite_time(view.captured_t)) view.captured_t = t;
      view.yaw_deg = bounded(d, "head_yaw_deg", 0, 720) + bounded(d, "body_yaw_deg", 0, 720);
      view.width = static_cast<int>(bounded(d, "width", 0, 1e5));
      view.height = static_cast<int>(bounded(d, "height", 0, 1e5));
      view.hfov_deg = std::clamp(bounded(d, "hfov_deg", 60.9, 360), 1.0, 179.0);
      const std::string name = "view" + std::to_string(v) + ".jpg";
      if (files.count(name)) view.image = files[name];
    } else if (type == "detections") {
      const int v = static_cast<int>(bounded(d, "view", -1, 16));
      if (!views.count(v)) continue;
      auto& view = views[v];
      view.detected_t = t;
      view.boxes.clear();
      if (d.contains("boxes") && d["boxes"].is_array())
        for (const auto& b : d["boxes"]) {
          if (!b.contains("box") || !b["box"].is_array() || b["box"].size() != 4) continue;
          TimelineBox box;
          box.label = str(b, "label");
          box.object = str(b, "object");
          box.confidence = num(b, "confidence");
          const auto& r = b["box"];
          bool ok = true;
          double c[4];
          for (std::size_t k = 0; k < 4; ++k) {
            ok = ok && r[k].is_number() && std::isfinite(r[k].get<double>()) && std::fabs(r[k].get<double>()) < 1e5;
            c[k] = ok ? r[k].get<double>() : 0;
          }
          if (!ok) continue;
          box.box = {c[0], c[1], c[2], c[3]};
          view.boxes.push_back(box);
        }
    } else if (type == "sound_classes") {
      tl.classes_t = t;
      tl.classes.clear();
      if (d.contains("classes") && d["classes"].is_array())
        for (const auto& c : d["classes"]) tl.classes.emplace_back(str(c, "name"), num(c, "p"));
      if (d.contains("clip_start_s") && have_onset) {
        tl.clip_start_t = num(d, "clip_start_s") - tl.onset_robot_s;
        if (!finite_time(tl.clip_start_t)) tl.clip_start_t = 0;
      }
    } else if (type == "motion_planned") {
      tl.motion_t = t;
      tl.fear_class = str(d, "fear_class");
    } else if (type == "verdict") {
      tl.verdict_t = t;
      tl.verdict = str(d, "verdict");
      tl.sentence = str(d, "sentence");
      tl.verdict_object = str(d, "object");
      tl.verdict_instance = str(d, "instance");
    } else if (type == "speech") {
      speech_t = t;
      tl.speech_text = str(d, "text");
      tl.speech_duration_s = std::clamp(bounded(d, "duration_s", 0, 600), 0.0, 600.0);
    } else if (type == "trial_done") {
      have_done = true;
      tl.duration_s = t;
      if (tl.sentence.empty()) tl.sentence = str(d, "sentence");
      if (tl.verdict.empty()) tl.verdict = str(d, "verdict");
    }
  }
  if (!have_onset) throw VideoError("trial " + tl.id + " has no loud_sound event");
  if (!have_done) throw VideoError("trial " + tl.id + " has no trial_done event");
  if (tl.duration_s <= 0) throw VideoError("trial " + tl.id + " has a non-positive duration");

  for (auto& [index, view] : views) {
    if (view.image.empty()) continue;  // a frame event whose image was not stored
    tl.views.push_back(view);
  }
  if (tl.views.empty()) throw VideoError("trial " + tl.id + " has no stored camera view (view0.jpg …)");
  std::stable_sort(tl.joints.begin(), tl.joints.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  tl.onset_yaw_deg = tl.joints.empty() ? tl.views.front().yaw_deg : tl.yaw_deg_at(0.0);

  if (speech_t >= 0) {
    // say() returns when the speech ended on a robot that blocks while speaking (SimRobot by
    // default, NAO); one that does not block started it right after the verdict.
    tl.speech_start_t = std::max(tl.verdict_t >= 0 ? tl.verdict_t : 0.0, speech_t - tl.speech_duration_s);
    if (files.count("speech.wav")) tl.speech_wav = files["speech.wav"];
    tl.duration_s = std::max(tl.duration_s, tl.speech_start_t + tl.speech_duration_s);
  }
  return tl;
}

TrialTimeline load_timeline(store::Store& store, const std::string& trial_id) {
  if (!store::is_safe_name(trial_id)) throw VideoError("bad trial id '" + trial_id + "'");
  const auto trial = store.trial(trial_id);
  if (!trial) throw VideoError("no such trial '" + trial_id + "'");
  return timeline_from_stored(*trial, store.media_list(trial_id));
}

}  // namespace startle::video
