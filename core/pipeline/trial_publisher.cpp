#include "core/pipeline/trial_publisher.hpp"

#include "core/vision/angular_distance.hpp"

namespace startle::pipeline {
namespace {
constexpr double kDeg = 180.0 / M_PI;
}  // namespace

template <typename P>
void TrialPublisher::publish(const std::string& trial, double t, P payload, std::shared_ptr<const std::vector<std::uint8_t>> jpeg) {
  auto e = make_event(trial, t, std::move(payload));
  e.jpeg = std::move(jpeg);
  bus_.publish(std::move(e));
}

void TrialPublisher::state(const std::string& trial, const char* state, bool armed, const std::string& robot_kind) {
  publish(trial, 0.0, payload::State{state, armed, robot_kind});
}

void TrialPublisher::trial_started(const TrialRecord& rec, double t, const std::string& robot_kind) {
  publish(rec.id, t, payload::TrialStarted{rec.scenario, rec.source, robot_kind, rec.expected_verdict, rec.seed});
}

void TrialPublisher::loud_sound(const TrialRecord& rec) {
  payload::SoundOnset p;
  p.sound = rec.onset;
  p.world_azimuth_deg = rec.world_azimuth_deg;
  p.true_azimuth_deg = rec.true_azimuth_deg;
  publish(rec.id, 0.0, std::move(p));
}

void TrialPublisher::sound_direction(const TrialRecord& rec, const LoudSound& refined, double t) {
  payload::SoundDirection p;
  p.azimuth_deg = refined.azimuth_deg;
  p.elevation_deg = refined.elevation_deg;
  p.confidence = refined.confidence;
  p.world_azimuth_deg = rec.world_azimuth_deg;
  p.reaimed_from_deg = rec.reaimed_from_deg.value_or(rec.world_azimuth_deg);
  publish(rec.id, t, std::move(p));
}

void TrialPublisher::other_sound(const LoudSound& s, const std::string& trial, double t, const std::string& reason, bool queued) {
  payload::SoundOnset p;
  p.sound = s;
  p.ignored = !queued;
  p.queued = queued;
  if (!queued) p.reason = reason;
  publish(trial, t, std::move(p));
}

void TrialPublisher::motion_planned(const TrialRecord& rec, const ArmReaction& arms, double t) {
  publish(rec.id, t, payload::MotionPlanned{arms.fear_class, rec.seed, rec.turn_plan.target, arms.human, arms.joints});
}

void TrialPublisher::frame(const std::string& trial, const ViewRecord& v, double t) {
  payload::Frame f;
  f.view = v.index;
  f.view_azimuth_deg = v.view_azimuth_deg;
  f.head_yaw_deg = v.head_yaw_rad * kDeg;
  f.head_pitch_deg = v.head_pitch_rad * kDeg;
  f.body_yaw_deg = v.body_yaw_rad * kDeg;
  f.width = v.width;
  f.height = v.height;
  f.t_s = v.t_s;
  publish(trial, t, std::move(f), v.jpeg);
}

void TrialPublisher::detections(const TrialRecord& rec, const ViewRecord& view, double detection_ms, double t) {
  payload::Detections d;
  d.view = view.index;
  d.width = view.width;
  d.height = view.height;
  d.detection_ms = detection_ms;
  for (std::size_t i = 0; i < view.detections.size() && i < view.bearings_deg.size(); ++i)
    d.boxes.push_back({view.detections[i], view.bearings_deg[i],
                       vision::normalised_angular_distance(view.bearings_deg[i], rec.world_azimuth_deg, distance_scale_deg_)});
  publish(rec.id, t, std::move(d));
}

void TrialPublisher::sound_classes(const std::string& trial, const Heard& h, const std::string& clip_path, double t) {
  payload::SoundClasses s;
  s.names = h.class_names;
  s.probabilities = h.probabilities;
  s.clip_start_s = h.clip.clip_start_s;
  s.clip_duration_s = h.clip.clip.duration_s();
  s.classification_ms = h.classification_ms;
  s.early = h.early;
  s.clips_classified = h.clips_classified;
  s.clip_path = clip_path;
  publish(trial, t, std::move(s));
}

void TrialPublisher::scores_and_verdict(const TrialRecord& rec, double t) {
  publish(rec.id, t, payload::Scores{rec.pairs, others_share_});
  publish(rec.id, t, payload::Verdict{*rec.verdict, rec.sentence, rec.expected_verdict});
}

void TrialPublisher::speech(const std::string& trial, const robot::Speech& s, double t) {
  publish(trial, t, payload::Speech{s.text, s.wav.string(), s.duration_s});
}

void TrialPublisher::ended(const TrialRecord& rec, double t) {
  publish(rec.id, t, payload::Timings{rec.timings});
  if (rec.state == "aborted") {
    publish(rec.id, t, payload::TrialAborted{rec.abort_reason, rec.abort_stage});
    return;
  }
  publish(rec.id, t, payload::TrialDone{rec.verdict ? rec.verdict->label() : "", rec.sentence, rec.expected_verdict, rec.timings});
}

void TrialPublisher::not_started(const TrialRecord& rec) {
  publish(rec.id, 0.0, payload::TrialAborted{rec.abort_reason, rec.abort_stage});
}

void TrialPublisher::joints(const std::string& trial, const robot::JointState& s, double t) {
  publish(trial, t, payload::Joints{s.t_s, s.angles});
}

void TrialPublisher::audio_level(const audio::AudioLevel& l) {
  if (l.rms_dbfs.empty() || l.peak_dbfs.empty()) return;
  publish("", l.t_s, payload::AudioLevel{l});
}

}  // namespace startle::pipeline
