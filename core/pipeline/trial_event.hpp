// What the pipeline publishes as each stage of a trial completes: a TrialEvent whose payload is
// the stage's result as a typed struct (no JSON, no transport: the server turns payloads into
// JSON in one place, server/events/event_json.cpp, for the WebSocket and the store). Camera
// frames carry their JPEG bytes beside the payload so they are never base64-encoded.
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/audio/audio_level.hpp"
#include "core/fusion/source_scorer.hpp"
#include "core/pipeline/ports.hpp"
#include "core/pipeline/stage_timings.hpp"
#include "core/robot/robot.hpp"

namespace startle::pipeline {

// Event types, in trial order. `state` and `audio_level` / `joints` are also sent outside trials.
namespace event {
inline constexpr const char* kState = "state";              // robot/pipeline state changed
inline constexpr const char* kTrialStarted = "trial_started";
inline constexpr const char* kLoudSound = "loud_sound";     // onset time, azimuth, confidence
inline constexpr const char* kSoundDirection = "sound_direction";  // the turn was re-aimed here
inline constexpr const char* kMotionPlanned = "motion_planned";  // joint trajectory + human motion
inline constexpr const char* kFrame = "frame";              // one camera view (has jpeg)
inline constexpr const char* kDetections = "detections";    // boxes for a frame
inline constexpr const char* kSoundClasses = "sound_classes";
inline constexpr const char* kScores = "scores";            // Eq. 2 pair scores
inline constexpr const char* kVerdict = "verdict";
inline constexpr const char* kSpeech = "speech";
inline constexpr const char* kTimings = "timings";
inline constexpr const char* kTrialDone = "trial_done";
inline constexpr const char* kTrialAborted = "trial_aborted";
inline constexpr const char* kAudioLevel = "audio_level";  // microphone RMS/peak dBFS, ~10 Hz
inline constexpr const char* kJoints = "joints";
}  // namespace event

// One struct per event type (fields: core/pipeline/EVENTS.md). Angles in degrees unless *_rad.
namespace payload {
struct State {
  static constexpr const char* kType = event::kState;
  std::string state;  // a TrialState name
  bool armed = false;
  std::string robot;  // "sim" | "naoqi" | ...
};
struct TrialStarted {
  static constexpr const char* kType = event::kTrialStarted;
  std::string scenario, source, robot, expected_verdict;
  std::uint64_t seed = 0;
};
struct SoundOnset {
  static constexpr const char* kType = event::kLoudSound;
  pipeline::LoudSound sound;
  std::optional<double> world_azimuth_deg;  // the trial's own sound
  std::optional<double> true_azimuth_deg;   // simulation
  bool ignored = false, queued = false;
  std::string reason;                       // ignored: why
};
// The hearing's refined direction (its longer DOA window), when it re-aimed the turn.
struct SoundDirection {
  static constexpr const char* kType = event::kSoundDirection;
  double azimuth_deg = 0, elevation_deg = 0, confidence = 0;  // head frame at the onset
  double world_azimuth_deg = 0, reaimed_from_deg = 0;        // trial frame: now and before
};
struct MotionPlanned {
  static constexpr const char* kType = event::kMotionPlanned;
  std::string fear_class;
  std::uint64_t seed = 0;
  robot::TurnTarget turn;
  HumanMotion human;
  robot::JointTrajectory joints;
};
struct Frame {
  static constexpr const char* kType = event::kFrame;
  int view = -1;  // 0..2 for a trial's views, -1 live
  bool live = false;
  double view_azimuth_deg = 0, head_yaw_deg = 0, head_pitch_deg = 0, body_yaw_deg = 0;
  int width = 0, height = 0;
  double t_s = 0;
};
struct DetectionBox {
  DetectedObject detection;
  double bearing_deg = 0, distance = 1;
};
struct Detections {
  static constexpr const char* kType = event::kDetections;
  int view = 0, width = 0, height = 0;
  double detection_ms = -1;
  std::vector<DetectionBox> boxes;
};
struct SoundClasses {
  static constexpr const char* kType = event::kSoundClasses;
  std::vector<std::string> names;
  std::vector<float> probabilities;
  double clip_start_s = 0, clip_duration_s = 0, classification_ms = -1;
  bool early = false;
  int clips_classified = 0;
  std::string clip_path;  // "" when not written
};
struct Scores {
  static constexpr const char* kType = event::kScores;
  std::vector<fusion::PairScore> pairs;
  double others_share = 0.05;  // pie-chart grouping
};
struct Verdict {
  static constexpr const char* kType = event::kVerdict;
  fusion::Verdict verdict;
  std::string sentence, expected_verdict;
};
struct Speech {
  static constexpr const char* kType = event::kSpeech;
  std::string text, wav;
  double duration_s = 0;
};
struct Timings {
  static constexpr const char* kType = event::kTimings;
  StageTimings timings;
};
struct TrialDone {
  static constexpr const char* kType = event::kTrialDone;
  std::string verdict, sentence, expected_verdict;
  StageTimings timings;
};
struct TrialAborted {
  static constexpr const char* kType = event::kTrialAborted;
  std::string reason, stage;
};
struct Joints {
  static constexpr const char* kType = event::kJoints;
  double t_s = 0;
  std::map<std::string, double> angles;  // rad
};
struct AudioLevel {
  static constexpr const char* kType = event::kAudioLevel;
  audio::AudioLevel level;
};
using Any = std::variant<std::monostate, State, TrialStarted, SoundOnset, SoundDirection, MotionPlanned, Frame, Detections, SoundClasses,
                         Scores, Verdict, Speech, Timings, TrialDone, TrialAborted, Joints, AudioLevel>;
}  // namespace payload

struct TrialEvent {
  std::string type;      // the payload's kType
  std::string trial_id;  // empty outside a trial
  double t = 0.0;        // seconds since the trial's onset (or since start for non-trial events)
  std::int64_t seq = 0;  // assigned by the EventBus: strictly increasing
  payload::Any payload;
  std::shared_ptr<const std::vector<std::uint8_t>> jpeg;  // only for frame events

  template <typename P>
  const P* as() const { return std::get_if<P>(&payload); }

  // Events a subscriber may drop when it falls behind (newer ones replace them): live camera
  // frames, levels and joint samples — never the views a trial captured (the store keeps those).
  bool droppable() const {
    return (type == event::kFrame && trial_id.empty()) || type == event::kAudioLevel || type == event::kJoints;
  }
};

template <typename P>
TrialEvent make_event(std::string trial_id, double t, P payload) {
  TrialEvent e;
  e.type = P::kType;
  e.trial_id = std::move(trial_id);
  e.t = t;
  e.payload = std::move(payload);
  return e;
}

// An event with only its type (tests of the bus's ordering and dropping).
inline TrialEvent make_event(std::string type, std::string trial_id, double t) {
  TrialEvent e;
  e.type = std::move(type);
  e.trial_id = std::move(trial_id);
  e.t = t;
  return e;
}

}  // namespace startle::pipeline
