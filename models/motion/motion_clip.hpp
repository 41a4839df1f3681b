// The motion clip: a demonstration of both arms as MediaPipe Pose world landmarks 11–16 over
// time, with its frame rate, fear class, subject and source. Stored as one JSON file per clip;
// also imports raw MediaPipe Pose output so real recordings drop in.
#pragma once
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/kinematics/human_arm_frame.hpp"

namespace startle::motion {

class MotionDataError : public std::runtime_error {
 public:
  MotionDataError(const std::string& where, const std::string& reason) : std::runtime_error(where + ": " + reason) {}
};

struct MotionClip {
  std::string id;          // unique within a dataset (the file stem when read from disk)
  double fps = 30.0;
  std::vector<kinematics::HumanArmFrame> frames;
  std::string fear_class;
  std::string subject;
  std::string source;      // provenance: "synthetic seed=…", a video file name, …
  double duration_s() const { return frames.size() < 2 ? 0.0 : (frames.size() - 1) / fps; }
};

// Format "startle.motion_clip" v1: {"format","version","id","fps","fear_class","subject",
// "source","landmarks":[11,13,15,12,14,16],"frames":[[18 numbers: l_shoulder xyz, l_elbow,
// l_wrist, r_shoulder, r_elbow, r_wrist], …]}.
void write_motion_clip(const std::filesystem::path& file, const MotionClip& clip);
MotionClip read_motion_clip(const std::filesystem::path& file);
MotionClip parse_motion_clip(const std::string& json_text, const std::string& origin);

// Every *.json clip in a folder, sorted by file name. Throws if the folder has none.
std::vector<MotionClip> read_motion_dir(const std::filesystem::path& dir);

// MediaPipe Pose output: {"fps": F, "frames": [f, …]} where each frame f is an array of 33
// landmarks, or an object with "pose_world_landmarks" (or "landmarks") holding that array,
// each landmark {"x","y","z","visibility"} or [x, y, z, visibility]; a missing/empty frame or a
// landmark with visibility < min_visibility is filled by linear interpolation over time.
struct MediaPipeImportOptions {
  std::string fear_class;
  std::string subject = "unknown";
  double min_visibility = 0.5;
};
MotionClip import_mediapipe_pose(const std::filesystem::path& file, const MediaPipeImportOptions& options);
// The same import from an already parsed document (e.g. an upload); `origin` names it in errors,
// and the clip's id and source are left for the caller.
MotionClip import_mediapipe_pose_json(const nlohmann::json& doc, const std::string& origin,
                                      const MediaPipeImportOptions& options);

// Linear resampling in time to another frame rate (same start, duration floored to the grid).
MotionClip resample_clip(const MotionClip& clip, double fps);

}  // namespace startle::motion
