// The stimulus style of a trial video: NAO's rendered body, seen by a third-person camera
// (default: front three-quarter view), performing the trial's executed head turn and arm motion
// in real time — the joint angles the robot reported, interpolated at each frame's time — with no
// text, boxes or camera view that could give the condition away. What participants of a survey
// watch (core/video/README.md; the analysis style is frame_renderer).
#pragma once
#include <opencv2/core.hpp>

#include "core/kinematics/nao_model.hpp"
#include "core/video/capsule_raster.hpp"
#include "core/video/trial_timeline.hpp"

namespace startle::video {

struct StimulusOptions {
  int width = 1280, height = 720, fps = 30;
  // The camera on a sphere around NAO's torso: azimuth from the robot's front toward its left,
  // elevation above the torso, distance, vertical field of view.
  double camera_azimuth_deg = 30, camera_elevation_deg = 8, camera_distance_m = 1.5, camera_fov_deg = 30;
};

// The scene camera of the options (looking at NAO's middle, standing on the floor).
SceneCamera stimulus_camera(const StimulusOptions& options);

class StimulusRenderer {
 public:
  StimulusRenderer(const TrialTimeline& timeline, kinematics::NaoModel model, const StimulusOptions& options);
  cv::Mat render(double t) const;  // BGR, options' size

 private:
  const TrialTimeline& tl_;
  kinematics::NaoModel model_;
  CapsuleRaster raster_;
};

}  // namespace startle::video
