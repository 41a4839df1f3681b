// What the pipeline publishes as each stage of a trial completes. `data` is the stage's payload
// as plain JSON data (no transport knowledge: the server decides how to send it). Camera
// frames carry their JPEG bytes separately so they are never base64-encoded.
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace startle::pipeline {

// Event types, in trial order. `state` and `audio_level` / `joints` are also sent outside trials.
namespace event {
inline constexpr const char* kState = "state";              // robot/pipeline state changed
inline constexpr const char* kTrialStarted = "trial_started";
inline constexpr const char* kLoudSound = "loud_sound";     // onset time, azimuth, confidence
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

struct TrialEvent {
  std::string type;
  std::string trial_id;  // empty outside a trial
  double t = 0.0;        // seconds since the trial's onset (or since start for non-trial events)
  std::int64_t seq = 0;  // assigned by the EventBus: strictly increasing
  nlohmann::json data = nlohmann::json::object();
  std::shared_ptr<const std::vector<std::uint8_t>> jpeg;  // only for frame events

  // Events a subscriber may drop when it falls behind (newer ones replace them): live camera
  // frames, levels and joint samples — never the views a trial captured (the store keeps those).
  bool droppable() const {
    return (type == event::kFrame && trial_id.empty()) || type == event::kAudioLevel || type == event::kJoints;
  }
};

inline TrialEvent make_event(std::string type, std::string trial_id, double t,
                             nlohmann::json data = nlohmann::json::object()) {
  TrialEvent e;
  e.type = std::move(type);
  e.trial_id = std::move(trial_id);
  e.t = t;
  e.data = std::move(data);
  return e;
}

}  // namespace startle::pipeline
