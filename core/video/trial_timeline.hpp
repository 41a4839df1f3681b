// A stored trial (Store::trial() JSON + its media) turned into what a video needs: every stage
// result with the trial time (seconds since the sound's onset) at which it became known, the
// measured head/arm joint samples and the files of the views and the speech.
#pragma once
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/store/store.hpp"

namespace startle::video {

struct TimelineBox {
  std::string label, object;  // object "" when the detector class maps to no scene object
  double confidence = 0;
  cv::Rect2d box;             // pixels of the view
};

struct TimelineView {
  int index = 0;
  double captured_t = 0;      // trial time of the capture
  double detected_t = -1;     // trial time its detections were published (-1: never)
  double yaw_deg = 0;         // head + body yaw when captured (trial frame)
  double hfov_deg = 60.9;
  int width = 0, height = 0;
  std::filesystem::path image;
  std::vector<TimelineBox> boxes;
};

struct JointSample {
  double t = 0;
  std::map<std::string, double> angles;  // rad
};

struct TrialTimeline {
  std::string id, scenario, source;
  double duration_s = 0;          // onset → trial_done (and the end of the speech, if later)
  double onset_robot_s = 0;       // robot clock of the onset (t0_s)
  double azimuth_deg = 0;         // where the sound came from (trial frame)
  double onset_yaw_deg = 0;       // head + body yaw at the onset

  std::vector<TimelineView> views;
  std::vector<JointSample> joints;  // sorted by t

  double classes_t = -1;
  std::vector<std::pair<std::string, double>> classes;  // most likely first
  double clip_start_t = 0;         // trial time of the captured clip's first sample

  double motion_t = -1;
  std::string fear_class;

  double verdict_t = -1;
  std::string verdict, sentence;
  std::string verdict_object, verdict_instance;

  double speech_start_t = -1;      // when the robot started speaking (estimated, see .cpp)
  double speech_duration_s = 0;
  std::string speech_text;
  std::filesystem::path speech_wav;  // "" when no speech audio is stored
  std::filesystem::path clip_wav;    // the captured clip (media kind "clip"), "" if none

  // Head + body yaw (deg) at trial time t, interpolated between joint samples; before the first
  // sample the onset yaw.
  double yaw_deg_at(double t) const;
  // Joint angles at t, linearly interpolated (empty when no samples).
  std::map<std::string, double> angles_at(double t) const;
};

// Throws VideoError when the trial did not complete (status must be "done"), has no loud_sound
// or trial_done event, or no stored camera view.
TrialTimeline timeline_from_stored(const nlohmann::json& trial, const std::vector<store::MediaInfo>& media);

// Loads it from the store; VideoError for an unknown trial id.
TrialTimeline load_timeline(store::Store& store, const std::string& trial_id);

}  // namespace startle::video
