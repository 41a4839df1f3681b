// Capsule self-collision model of NAO's arms: forearms and hands (and upper arms against the
// head) must stay out of the head, torso and the other arm. A colliding pose is pushed to a
// nearby free one by minimum-norm joint steps along the clearance gradients.
#pragma once

#include <string>

#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

struct ArmsPose {
  ArmAngles left{}, right{};
  ArmAngles& arm(ArmSide s) { return s == ArmSide::left ? left : right; }
  const ArmAngles& arm(ArmSide s) const { return s == ArmSide::left ? left : right; }
};

struct CollisionParams {
  double margin_m = 0.003;  // pushed-out poses keep at least about this clearance
  int max_iterations = 40;
  double damping = 1e-8;    // of the minimum-norm step (m²)
};

struct Clearance {
  double min_clearance_m = 0;  // smallest (distance − radii) over all checked pairs; < 0 = collision
  std::string first, second;   // the pair that attains it, e.g. "left_hand" / "head"
};

Clearance min_clearance(const NaoModel& model, const ArmsPose& pose);
bool in_self_collision(const NaoModel& model, const ArmsPose& pose);

struct CollisionResolution {
  ArmsPose pose;
  bool adjusted = false;       // the input collided and was changed
  bool used_fallback = false;  // the gradient push failed; moved towards `known_free` instead
};

// `known_free` (e.g. the previous frame; null = the limit-clamped zero pose) must be free; it is
// the fallback end of a bisection when the gradient push does not converge. Joint limits hold.
CollisionResolution resolve_self_collision(const NaoModel& model, const ArmsPose& pose, const CollisionParams& params,
                                           const ArmsPose* known_free = nullptr);

// Every joint at 0 clamped into its limits (arms forward, elbows nearly straight).
ArmsPose limit_clamped_zero_pose(const NaoModel& model);

}  // namespace startle::kinematics
