// Draws one video frame of a trial at trial time t: the robot's camera view (the captured views
// as they were taken, panned by the head's yaw while it turns between them), the detector's
// boxes once known, the arm drawing from the measured joints, and the stage captions (heard
// sound, verdict, the sentence while it is spoken). Also the survey video's title cards.
#pragma once
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/kinematics/nao_model.hpp"
#include "core/video/trial_timeline.hpp"

namespace startle::video {

class FrameRenderer {
 public:
  // Decodes the views' images once; VideoError when an image is unreadable.
  FrameRenderer(const TrialTimeline& timeline, kinematics::NaoModel model, int width, int height);
  cv::Mat render(double t) const;  // BGR, width × height

 private:
  void draw_camera(cv::Mat& area, double t) const;
  void draw_captions(cv::Mat& area, double t) const;

  const TrialTimeline& tl_;
  kinematics::NaoModel model_;
  int width_, height_;
  std::vector<cv::Mat> images_;  // per tl_.views entry
};

// A title card: the title centred, `subtitle` lines below it.
cv::Mat render_title_card(int width, int height, const std::string& title, const std::vector<std::string>& subtitle);

}  // namespace startle::video
