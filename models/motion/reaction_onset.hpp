// When a recorded reaction starts, and a copy of the clip that starts the way a startle does:
// motion capture is cut from narrations and begins anywhere before (or after) the movement, while
// the fear module's motions start 70–140 ms after the sound (nao.md). Aligning the onset lets the
// networks learn people's postures and dynamics without learning a narration's random lead-in.
#pragma once
#include <cstdint>

#include "models/motion/motion_clip.hpp"

namespace startle::motion {

struct ReactionOnsetOptions {
  // The same rule as the realism test's window (motion_features.hpp): the first frame where the
  // faster wrist (shoulder-relative, smoothed) reaches this fraction of the clip's peak speed.
  double onset_fraction = 0.2;
  double smooth_sigma_s = 0.05;
};

// Seconds from the clip's first frame to its reaction onset (0 for a clip that starts moving).
// Throws std::invalid_argument for a clip with fewer than 2 frames or a non-positive rate.
double reaction_onset_s(const MotionClip& clip, const ReactionOnsetOptions& options = {});

// The clip re-cut so that its onset lies `lead_s` after the first frame: earlier frames are
// dropped, or the first frame is held for the missing time. Rate, ids and labels are kept.
MotionClip align_reaction_onset(const MotionClip& clip, double lead_s, const ReactionOnsetOptions& options = {});

}  // namespace startle::motion
