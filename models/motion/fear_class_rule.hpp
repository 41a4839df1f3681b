// Sorts a recorded arm motion into one of the paper's seven fear classes (or none) from where the
// wrists go: the reaction's "peak pose" relative to the shoulders, the chest and the head. Used to
// label motion capture (`startle label motion`) so each class's network can learn from people.
//
// Body frame, per frame: origin = the shoulders' midpoint; unit = the clip's median shoulder
// width (≈ 0.35–0.40 m, so heights compare across bodies); x = the subject's left, u = up,
// f = forward (MediaPipe's x, −y, −z). In these units the head's side is at |x| ≈ 0.3–0.9 and
// u ≈ −0.35…0.25 (a wrist covering an ear sits at shoulder height), the top of the head at
// u > 0.25, the face in front at f > 0.45, the chest at u ≈ −0.9…−0.3.
//
// Peak pose: after the reaction onset (reaction_onset.hpp) and within `window_s`, the frames
// whose summed wrist displacement from the onset pose is at least `hold_fraction` of its
// maximum, averaged (the hold, not one noisy frame). A wrist "moved" when it is `moved_min`
// shoulder widths away from its onset position.
//
// The rules, first match wins (both = both wrists moved):
//   arms_flung_up      both up (u > 0.2) and far out (mean |x| > 0.9), or both above the head (u > 1)
//   beside the head    both u > −0.35, 0.3 ≤ |x| ≤ 0.9, f < 0.5: cover_head when their mean
//                      height is above 0.25 (on top of the head), else cover_ears
//   hands_to_face      both at face height (−0.35 < u ≤ 0.4), near the midline (|x| < 0.3), in front (f > 0.45)
//   hands_to_chest     both at chest height (−0.9 < u ≤ −0.25), |x| < 0.35, f > 0.25
//   one wrist at least 0.5 higher than the other (and one moved), the higher one above u > −0.35:
//     hand_to_mouth      near the midline (|x| < 0.45) and in front (f > 0.3)
//     shield_sound_side  out to the side (|x| ≥ 0.45) or far forward (f > 0.9)
//   otherwise none.
// Thresholds were set on startle's synthetic demonstrations, whose keyframes encode the classes,
// before any real clip was sorted; a second synthetic seed then showed demonstrations with one
// hand higher than the other falling between cover_head and cover_ears, so those two share one
// test split by mean height, and the chest band was widened by 0.05 (MODEL.md has the counts).
// The real clips were sorted again after that change.
#pragma once
#include <Eigen/Core>
#include <string>

#include "models/motion/motion_clip.hpp"

namespace startle::motion {

struct FearClassRuleOptions {
  double window_s = 2.5;
  double hold_fraction = 0.8;
  double moved_min = 0.3;  // shoulder widths
};

struct FearClassVerdict {
  std::string fear_class;  // one of the seven, or "" when no rule matches
  std::string rule;        // which rule decided, or why none did
  double onset_s = 0, peak_s = 0;
  Eigen::Vector3d left_wrist = Eigen::Vector3d::Zero(), right_wrist = Eigen::Vector3d::Zero();  // peak pose (x, u, f)
  double left_moved = 0, right_moved = 0;                                                       // shoulder widths
  double shoulder_width_m = 0;
};

// Throws std::invalid_argument for a clip with fewer than 2 frames or degenerate shoulders (< 5 cm).
FearClassVerdict classify_fear_motion(const MotionClip& clip, const FearClassRuleOptions& options = {});

}  // namespace startle::motion
