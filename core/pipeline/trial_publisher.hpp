// What a trial tells the world: each stage's result as a TrialEvent on the bus, its payload a
// typed struct (trial_event.hpp; fields: EVENTS.md). The server turns payloads into JSON.
#pragma once
#include <string>

#include "core/audio/audio_level.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/pipeline/hear_stage.hpp"
#include "core/pipeline/react_stage.hpp"
#include "core/pipeline/trial_record.hpp"

namespace startle::pipeline {

class TrialPublisher {
 public:
  TrialPublisher(EventBus& bus, double distance_scale_deg, double others_share)
      : bus_(bus), distance_scale_deg_(distance_scale_deg), others_share_(others_share) {}

  void state(const std::string& trial, const char* state, bool armed, const std::string& robot_kind);
  void trial_started(const TrialRecord& rec, double t, const std::string& robot_kind);
  void loud_sound(const TrialRecord& rec);  // the sound that started the trial (t = 0)
  // A sound that started nothing: ignored (with the reason) or queued for after this trial.
  // The turn was re-aimed on the hearing's refined direction (rec.world_azimuth_deg is the new one).
  void sound_direction(const TrialRecord& rec, const LoudSound& refined, double t);
  void other_sound(const LoudSound& s, const std::string& trial, double t, const std::string& reason, bool queued);
  void motion_planned(const TrialRecord& rec, const ArmReaction& arms, double t);
  void frame(const std::string& trial, const ViewRecord& view, double t);
  void detections(const TrialRecord& rec, const ViewRecord& view, double detection_ms, double t);
  void sound_classes(const std::string& trial, const Heard& heard, const std::string& clip_path, double t);
  void scores_and_verdict(const TrialRecord& rec, double t);
  void speech(const std::string& trial, const robot::Speech& speech, double t);
  void ended(const TrialRecord& rec, double t);  // timings, then trial_done or trial_aborted
  void not_started(const TrialRecord& rec);      // trial_aborted of a trial that never began
  void joints(const std::string& trial, const robot::JointState& s, double t);
  void audio_level(const audio::AudioLevel& level);

 private:
  template <typename P>
  void publish(const std::string& trial, double t, P payload, std::shared_ptr<const std::vector<std::uint8_t>> jpeg = nullptr);

  EventBus& bus_;
  double distance_scale_deg_, others_share_;
};

}  // namespace startle::pipeline
