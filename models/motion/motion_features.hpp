// A fixed-length kinematic description of one arm motion (wrist height and reach over time, peak
// wrist speed and its timing, jerk, left/right symmetry, elbows), in the same units for generated
// motions, synthetic demonstrations and motion capture, so a classifier can compare them.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "models/motion/motion_clip.hpp"

namespace startle::motion {

struct KinematicFeatureOptions {
  // Every clip is resampled to one rate so finite differences mean the same thing everywhere
  // (generated motions come at the robot's 50 fps, clips at their camera's or mocap's 30 fps).
  double fps = 30.0;
  // One smoother for all sources before differencing: the synthesiser adds tracker-like jitter on
  // purpose and jerk (a third difference) would otherwise measure that noise, not the movement.
  double smooth_sigma_s = 0.05;
  // Onset = first frame where the faster wrist reaches this fraction of the clip's peak speed.
  double onset_fraction = 0.2;
  // The features look at this long a stretch after the onset; shorter clips are left out.
  double window_s = 2.5;
};

// Names of the features, in vector order.
const std::vector<std::string>& kinematic_feature_names();

// The features of one clip; nullopt when the clip is shorter than onset + window. Positions are
// shoulder-relative and divided by the clip's arm length (median upper arm + median forearm), so
// bodies of different size compare by posture; height is −y (MediaPipe's y points down).
// Throws std::invalid_argument for a clip with a degenerate (< 1 cm) arm.
std::optional<Eigen::VectorXd> kinematic_features(const MotionClip& clip, const KinematicFeatureOptions& options);

// The features of many clips as rows, with the clips' subjects and classes alongside; clips too
// short for the window are counted in `skipped`.
struct FeatureTable {
  Eigen::MatrixXd rows;
  std::vector<std::string> subjects, fear_classes;
  std::size_t skipped = 0;
};
FeatureTable kinematic_feature_table(const std::vector<MotionClip>& clips, const KinematicFeatureOptions& options);

}  // namespace startle::motion
