#include "models/motion/reaction_onset.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "models/motion/arm_features.hpp"
#include "models/motion/post_process.hpp"

namespace startle::motion {

double reaction_onset_s(const MotionClip& clip, const ReactionOnsetOptions& o) {
  if (clip.frames.size() < 2 || !(clip.fps > 0))
    throw std::invalid_argument("reaction onset: clip '" + clip.id + "' needs 2 frames and a positive rate");
  if (!(o.onset_fraction > 0 && o.onset_fraction < 1) || o.smooth_sigma_s < 0)
    throw std::invalid_argument("reaction onset: bad options");
  const Eigen::MatrixXd c = gaussian_smooth(sequence_coords(clip.frames), o.smooth_sigma_s * clip.fps);
  const Eigen::Index n = c.cols();
  Eigen::VectorXd speed(n);
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Index a = std::max<Eigen::Index>(t - 1, 0), b = std::min<Eigen::Index>(t + 1, n - 1);
    double fastest = 0;
    for (int wrist_row : {3, 9})
      fastest = std::max(fastest, (c.block<3, 1>(wrist_row, b) - c.block<3, 1>(wrist_row, a)).norm() / double(b - a));
    speed(t) = fastest;
  }
  const double peak = speed.maxCoeff();
  Eigen::Index onset = 0;
  while (onset < n && speed(onset) < o.onset_fraction * peak) ++onset;
  return double(std::min(onset, n - 1)) / clip.fps;
}

MotionClip align_reaction_onset(const MotionClip& clip, double lead_s, const ReactionOnsetOptions& o) {
  if (!(lead_s >= 0)) throw std::invalid_argument("reaction onset: the lead must be >= 0 s");
  const auto onset = static_cast<std::ptrdiff_t>(std::lround(reaction_onset_s(clip, o) * clip.fps));
  const auto lead = static_cast<std::ptrdiff_t>(std::lround(lead_s * clip.fps));
  MotionClip out = clip;
  out.frames.clear();
  for (std::ptrdiff_t i = 0; i < lead - onset; ++i) out.frames.push_back(clip.frames.front());
  out.frames.insert(out.frames.end(), clip.frames.begin() + std::max<std::ptrdiff_t>(onset - lead, 0), clip.frames.end());
  return out;
}

}  // namespace startle::motion
