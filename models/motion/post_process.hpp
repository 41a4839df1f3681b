// Post-processing of generated arm motions (paper §3.1): constant upper-arm and forearm
// lengths, the paper's "hold" de-noising (a point that stays within a threshold for some
// frames is replaced by its average there), a zero-phase Gaussian smoother, and resampling to
// the robot's control rate. Works on 12 × N coordinate matrices (see arm_features.hpp).
#pragma once
#include <Eigen/Core>

namespace startle::motion {

struct PostProcessOptions {
  double denoise_threshold_m = 0.01;  // a point moving less than this …
  int denoise_min_frames = 4;         // … for at least this many frames is held at its mean
  double smooth_sigma_s = 0.06;       // Gaussian smoother width (0 = off)
  bool fix_bone_lengths = true;
};

// The paper's de-noise: for each of the four points, maximal runs whose positions stay within
// `threshold` of the run's first position and last ≥ min_frames are replaced by their mean.
Eigen::MatrixXd denoise_still_segments(const Eigen::MatrixXd& coords, double threshold_m, int min_frames);

// Zero-phase Gaussian smoothing along time; the kernel is renormalised at the ends so the
// first and last frames are not pulled toward zero.
Eigen::MatrixXd gaussian_smooth(const Eigen::MatrixXd& coords, double sigma_frames);

// Linear resampling of columns from fps_in to fps_out over the same duration.
Eigen::MatrixXd resample_columns(const Eigen::MatrixXd& m, double fps_in, double fps_out);

// Median upper-arm and forearm lengths over both arms and all frames.
Eigen::Vector2d median_bone_lengths(const Eigen::MatrixXd& coords);

// Moves each elbow along its shoulder→elbow ray to distance `upper`, then each wrist along the
// new-elbow→wrist ray to distance `fore`.
Eigen::MatrixXd fix_bone_lengths(const Eigen::MatrixXd& coords, double upper_m, double fore_m);

// All steps in order: de-noise, smooth, resample, bone lengths.
Eigen::MatrixXd post_process(const Eigen::MatrixXd& coords, double fps, double output_fps,
                             const PostProcessOptions& options);

}  // namespace startle::motion
