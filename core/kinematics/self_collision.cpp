#include "core/kinematics/self_collision.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <limits>
#include <string_view>
#include <vector>

#include "core/kinematics/arm_fk.hpp"
#include "core/kinematics/capsule.hpp"

namespace startle::kinematics {
namespace {

constexpr int kPoseDim = 2 * kArmJointCount;

enum class ArmLink { upper = 0, fore = 1, hand = 2 };

struct ArmCapsule {
  ArmSide side;
  ArmLink link;
  Eigen::Vector3d a, b;
  double radius;
  int driven_by;  // joints 0..driven_by-1 of its arm move it
};

struct PoseGeometry {
  std::array<ArmFrames, 2> frames;
  std::array<std::array<ArmCapsule, 3>, 2> capsules;
};

PoseGeometry geometry(const NaoModel& model, const ArmsPose& pose) {
  PoseGeometry g;
  const ArmRadii& r = model.arm_radii();
  for (ArmSide s : kArmSides) {
    const int i = static_cast<int>(s);
    g.frames[i] = arm_frames(model, s, pose.arm(s));
    const ArmPoints& p = g.frames[i].points;
    g.capsules[i] = {ArmCapsule{s, ArmLink::upper, p.shoulder, p.elbow, r.upper_arm, 2},
                     ArmCapsule{s, ArmLink::fore, p.elbow, p.wrist, r.forearm, 4},
                     ArmCapsule{s, ArmLink::hand, p.wrist, p.hand, r.hand, 5}};
  }
  return g;
}

std::string_view capsule_name(const ArmCapsule& c) {
  static constexpr std::string_view names[2][3] = {{"left_upper_arm", "left_forearm", "left_hand"},
                                                   {"right_upper_arm", "right_forearm", "right_hand"}};
  return names[static_cast<int>(c.side)][static_cast<int>(c.link)];
}

// One checked pair: an arm capsule against a body capsule or a capsule of the other arm.
struct PairResult {
  double clearance;
  Eigen::Matrix<double, 1, kPoseDim> gradient;  // of the clearance with respect to the pose
  std::string_view first, second;  // names live in the model or in capsule_name()
};

void add_point_gradient(Eigen::Matrix<double, 1, kPoseDim>& grad, const ArmFrames& f, const ArmCapsule& c,
                        const Eigen::Vector3d& point, const Eigen::Vector3d& normal, double sign) {
  const int base = static_cast<int>(c.side) * kArmJointCount;
  for (int j = 0; j < c.driven_by; ++j) grad[base + j] += sign * normal.dot(f.axes[j].cross(point - f.origins[j]));
}

template <typename Visit>
void for_each_pair(const NaoModel& model, const PoseGeometry& g, bool want_gradient, Visit&& visit) {
  auto normal_of = [](const SegmentClosest& sc, const Eigen::Vector3d& fallback) {
    const Eigen::Vector3d d = sc.on_first - sc.on_second;
    if (d.norm() > 1e-12) return Eigen::Vector3d(d / d.norm());
    return fallback.norm() > 1e-12 ? Eigen::Vector3d(fallback.normalized()) : Eigen::Vector3d(Eigen::Vector3d::UnitY());
  };
  for (ArmSide s : kArmSides) {
    const int i = static_cast<int>(s);
    for (const ArmCapsule& c : g.capsules[i]) {
      for (const BodyCapsule& b : model.body_capsules()) {
        if (c.link == ArmLink::upper && b.part != "head") continue;
        const SegmentClosest sc = closest_points(c.a, c.b, b.a, b.b);
        PairResult pr{sc.distance - c.radius - b.radius, Eigen::Matrix<double, 1, kPoseDim>::Zero(), capsule_name(c),
                      b.name};
        if (want_gradient) {
          const Eigen::Vector3d n = normal_of(sc, 0.5 * (c.a + c.b) - 0.5 * (b.a + b.b));
          add_point_gradient(pr.gradient, g.frames[i], c, sc.on_first, n, 1.0);
        }
        visit(pr);
      }
    }
  }
  // Forearm and hand of each arm against all three links of the other; each unordered pair once.
  const auto& L = g.capsules[0];
  const auto& R = g.capsules[1];
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      if (a == 0 && b == 0) continue;  // the upper arms cannot meet within the limits
      const SegmentClosest sc = closest_points(L[a].a, L[a].b, R[b].a, R[b].b);
      PairResult pr{sc.distance - L[a].radius - R[b].radius, Eigen::Matrix<double, 1, kPoseDim>::Zero(),
                    capsule_name(L[a]), capsule_name(R[b])};
      if (want_gradient) {
        const Eigen::Vector3d n = normal_of(sc, Eigen::Vector3d::UnitY());
        add_point_gradient(pr.gradient, g.frames[0], L[a], sc.on_first, n, 1.0);
        add_point_gradient(pr.gradient, g.frames[1], R[b], sc.on_second, n, -1.0);
      }
      visit(pr);
    }
  }
}

Eigen::Matrix<double, kPoseDim, 1> to_vector(const ArmsPose& p) {
  Eigen::Matrix<double, kPoseDim, 1> v;
  for (int j = 0; j < kArmJointCount; ++j) v[j] = p.left[j], v[kArmJointCount + j] = p.right[j];
  return v;
}

ArmsPose from_vector(const Eigen::Matrix<double, kPoseDim, 1>& v) {
  ArmsPose p;
  for (int j = 0; j < kArmJointCount; ++j) p.left[j] = v[j], p.right[j] = v[kArmJointCount + j];
  return p;
}

const JointInfo& pose_joint(const NaoModel& model, int k) {
  return model.arm_joint(k < kArmJointCount ? ArmSide::left : ArmSide::right, k % kArmJointCount);
}

}  // namespace

Clearance min_clearance(const NaoModel& model, const ArmsPose& pose) {
  Clearance out{std::numeric_limits<double>::infinity(), "", ""};
  for_each_pair(model, geometry(model, pose), false, [&](const PairResult& pr) {
    if (pr.clearance < out.min_clearance_m) out = {pr.clearance, std::string(pr.first), std::string(pr.second)};
  });
  return out;
}

bool in_self_collision(const NaoModel& model, const ArmsPose& pose) {
  bool hit = false;
  for_each_pair(model, geometry(model, pose), false, [&](const PairResult& pr) { hit = hit || pr.clearance < 0; });
  return hit;
}

ArmsPose limit_clamped_zero_pose(const NaoModel& model) {
  ArmsPose p;
  for (ArmSide s : kArmSides)
    for (int j = 0; j < kArmJointCount; ++j) p.arm(s)[j] = model.arm_joint(s, j).clamp(0.0);
  return p;
}

CollisionResolution resolve_self_collision(const NaoModel& model, const ArmsPose& pose, const CollisionParams& params,
                                           const ArmsPose* known_free) {
  CollisionResolution out{pose, false, false};
  if (!in_self_collision(model, pose)) return out;
  out.adjusted = true;
  Eigen::Matrix<double, kPoseDim, 1> q = to_vector(pose);
  for (int it = 0; it < params.max_iterations; ++it) {
    std::vector<PairResult> active;
    for_each_pair(model, geometry(model, from_vector(q)), true, [&](const PairResult& pr) {
      if (pr.clearance < params.margin_m) active.push_back(pr);
    });
    if (active.empty()) break;
    const int m = static_cast<int>(active.size());
    Eigen::MatrixXd G(m, kPoseDim);
    Eigen::VectorXd deficit(m);
    for (int k = 0; k < m; ++k) G.row(k) = active[k].gradient, deficit[k] = params.margin_m - active[k].clearance;
    // Minimum-norm step that closes every deficit (to first order); joints at a bound that the
    // step would push outward are frozen and the step is solved again without them.
    Eigen::Matrix<double, kPoseDim, 1> step;
    for (int pass = 0; pass < 2; ++pass) {
      const Eigen::MatrixXd A = G * G.transpose() + params.damping * Eigen::MatrixXd::Identity(m, m);
      step = G.transpose() * A.ldlt().solve(deficit);
      bool froze = false;
      for (int k = 0; k < kPoseDim; ++k) {
        const JointInfo& j = pose_joint(model, k);
        if ((q[k] >= j.max_rad && step[k] > 0) || (q[k] <= j.min_rad && step[k] < 0)) {
          if (G.col(k).squaredNorm() > 0) froze = true;
          G.col(k).setZero();
        }
      }
      if (!froze) break;
    }
    for (int k = 0; k < kPoseDim; ++k) q[k] = pose_joint(model, k).clamp(q[k] + step[k]);
  }
  ArmsPose pushed = from_vector(q);
  if (!in_self_collision(model, pushed)) {
    out.pose = pushed;
    return out;
  }
  // Fallback: the last free pose on the straight joint-space line from a known free pose.
  out.used_fallback = true;
  const ArmsPose anchor = known_free ? *known_free : limit_clamped_zero_pose(model);
  if (in_self_collision(model, anchor)) throw std::logic_error("resolve_self_collision: the fallback pose collides");
  const Eigen::Matrix<double, kPoseDim, 1> a = to_vector(anchor), b = to_vector(pushed);
  double lo = 0, hi = 1;
  for (int k = 0; k < 40; ++k) {
    const double mid = 0.5 * (lo + hi);
    (in_self_collision(model, from_vector(a + mid * (b - a))) ? hi : lo) = mid;
  }
  out.pose = from_vector(a + lo * (b - a));
  return out;
}

}  // namespace startle::kinematics
