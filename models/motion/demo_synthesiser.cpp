#include "models/motion/demo_synthesiser.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>

namespace startle::motion {
namespace {

using Eigen::Vector3d;

// Arm-local coordinates: (out = away from the body midline, up, forward toward the camera),
// metres from the shoulder for the reference body (0.30 m upper arm, 0.25 m forearm). Only the
// resulting segment directions are kept, so any body size can perform the pose.
struct PoseHint {
  Vector3d elbow, wrist;
};

struct ArmDirections {
  Vector3d upper, fore;  // unit vectors
};

struct ClassSpec {
  PoseHint lead, other;
};

const PoseHint kRest{{0.04, -0.29, 0.05}, {0.06, -0.53, 0.12}};

const std::map<std::string, ClassSpec>& class_specs() {
  static const std::map<std::string, ClassSpec> specs = [] {
    std::map<std::string, ClassSpec> m;
    auto both = [](PoseHint p) { return ClassSpec{p, p}; };
    m["hands_to_face"] = both({{0.02, -0.14, 0.26}, {-0.13, 0.16, 0.22}});
    m["cover_head"] = both({{0.22, 0.17, 0.08}, {-0.08, 0.36, 0.04}});
    m["cover_ears"] = both({{0.24, -0.06, 0.17}, {-0.05, 0.20, 0.02}});
    m["hands_to_chest"] = both({{0.07, -0.27, 0.09}, {-0.14, -0.08, 0.16}});
    m["arms_flung_up"] = both({{0.20, 0.17, 0.12}, {0.33, 0.39, 0.18}});
    m["shield_sound_side"] = {{{0.16, 0.02, 0.25}, {0.24, 0.20, 0.40}}, {{0.06, -0.27, 0.10}, {-0.12, -0.10, 0.18}}};
    m["hand_to_mouth"] = {{{0.03, -0.16, 0.25}, {-0.15, 0.15, 0.15}}, {{0.06, -0.28, 0.08}, {0.00, -0.38, 0.26}}};
    return m;
  }();
  return specs;
}

ArmDirections directions(const PoseHint& h) {
  const Vector3d u = h.elbow.normalized();
  Vector3d v = h.wrist - 0.30 * u;
  if (v.norm() < 1e-6) v = u;
  return {u, v.normalized()};
}

Vector3d slerp(const Vector3d& a, const Vector3d& b, double s) {
  const double c = std::clamp(a.dot(b), -1.0, 1.0);
  const double angle = std::acos(c);
  if (angle < 1e-6) return ((1 - s) * a + s * b).normalized();
  return (std::sin((1 - s) * angle) * a + std::sin(s * angle) * b) / std::sin(angle);
}

ArmDirections blend(const ArmDirections& a, const ArmDirections& b, double s) {
  return {slerp(a.upper, b.upper, s), slerp(a.fore, b.fore, s)};
}

double minimum_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

// Piecewise minimum-jerk motion through timed keyframes (held before the first, after the last).
struct Keyframe {
  double t;
  ArmDirections pose;
};

ArmDirections pose_at(const std::vector<Keyframe>& keys, double t) {
  if (t <= keys.front().t) return keys.front().pose;
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (t < keys[i].t) return blend(keys[i - 1].pose, keys[i].pose, minimum_jerk((t - keys[i - 1].t) / (keys[i].t - keys[i - 1].t)));
  return keys.back().pose;
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Measurement noise of a pose tracker: white jitter plus a slowly wandering bias; depth (z)
// is about twice as noisy as the image-plane axes.
struct TrackerNoise {
  Vector3d drift = Vector3d::Zero();
  Vector3d sample(std::mt19937_64& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    const Vector3d scale(1.0, 1.0, 2.0);
    for (int k = 0; k < 3; ++k) drift(k) = 0.97 * drift(k) + 0.0015 * scale(k) * n(rng);
    return drift + Vector3d(0.004 * n(rng), 0.004 * n(rng), 0.008 * n(rng));
  }
};

}  // namespace

std::vector<BodySize> default_bodies() {
  return {{"subject_a", 0.30, 0.25, 0.18, 0.50}, {"subject_b", 0.27, 0.23, 0.16, 0.46}};
}

const std::vector<std::string>& synthesiser_classes() {
  static const std::vector<std::string> names{"hands_to_face",  "cover_head",        "cover_ears",   "hands_to_chest",
                                              "arms_flung_up", "shield_sound_side", "hand_to_mouth"};
  return names;
}

MotionClip synthesise_demo(const std::string& fear_class, const BodySize& body, std::uint64_t seed, double fps) {
  const auto it = class_specs().find(fear_class);
  if (it == class_specs().end()) throw std::invalid_argument("synthesiser: unknown fear class '" + fear_class + "'");
  if (!(fps > 0) || fps > 1000) throw std::invalid_argument("synthesiser: fps out of range");
  std::mt19937_64 rng(seed);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  std::normal_distribution<double> gauss(0.0, 1.0);

  // Startle timing: reaction onset ≈ 100 ms after the sound, peak 300–600 ms, hold, slower return.
  const double total = uni(4.0, 7.0);
  const double onset = uni(0.07, 0.14);
  const double peak = uni(0.30, 0.60);
  const double back = uni(0.9, 1.6);
  const double tail = uni(0.2, 0.8);
  const double hold_end = std::max(peak + 0.8, total - tail - back);
  const bool left_leads = uni(0, 1) < 0.5;

  auto jitter = [&](const PoseHint& h, double s) {
    PoseHint j = h;
    for (int k = 0; k < 3; ++k) {
      j.elbow(k) += s * gauss(rng);
      j.wrist(k) += s * gauss(rng);
    }
    return j;
  };
  const ArmDirections rest = directions(kRest);
  // Per arm: which pose, amplitude (how far toward it), timing lag; the lead arm is the
  // larger, earlier one.
  struct ArmPlan {
    std::vector<Keyframe> keys;
  };
  std::array<ArmPlan, 2> plans;  // [0] = left, [1] = right
  const double amplitude = uni(0.8, 1.0);
  for (int side = 0; side < 2; ++side) {
    const bool lead = (side == 0) == left_leads;
    const PoseHint& target = lead ? it->second.lead : it->second.other;
    const double a = lead ? amplitude : amplitude * uni(0.85, 1.0);
    const double lag = lead ? 0.0 : uni(0.0, 0.12);
    const ArmDirections rest_j = directions(jitter(kRest, 0.01));
    const ArmDirections peak_pose = blend(rest_j, directions(jitter(target, 0.025)), a);
    const ArmDirections hold_pose = blend(rest_j, blend(peak_pose, directions(jitter(target, 0.02)), 0.5), uni(0.88, 0.97));
    const double end_hold = hold_end + (lead ? 0.0 : uni(-0.15, 0.15));
    plans[side].keys = {{onset + lag, rest_j},
                        {peak + lag, peak_pose},
                        {end_hold, hold_pose},
                        {end_hold + back * uni(0.9, 1.1), blend(rest, rest_j, 0.5)}};
  }

  const double hw = body.shoulder_half_width_m;
  const Vector3d l_shoulder(hw, -body.shoulder_height_m, 0.0), r_shoulder(-hw, -body.shoulder_height_m, 0.0);
  // Physiological tremor, 8–12 Hz, a millimetre or two at the wrist.
  std::array<Vector3d, 2> phase;
  for (auto& p : phase) p = Vector3d(uni(0, 2 * std::numbers::pi), uni(0, 2 * std::numbers::pi), uni(0, 2 * std::numbers::pi));
  const double tremor_hz = uni(8.0, 12.0), tremor_m = uni(0.001, 0.0025);
  std::array<TrackerNoise, 6> noise;

  MotionClip clip;
  clip.fps = fps;
  clip.fear_class = fear_class;
  clip.subject = body.subject;
  clip.source = "synthetic (startle demo_synthesiser, seed " + std::to_string(seed) + ")";
  const std::size_t n = static_cast<std::size_t>(std::floor(total * fps)) + 1;
  clip.frames.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = i / fps;
    // A small startle shrug lifts both shoulders around the peak.
    const double shrug = 0.012 * (minimum_jerk((t - onset) / (peak - onset)) - minimum_jerk((t - hold_end) / back));
    const Vector3d lift(0, -shrug, 0);
    auto& f = clip.frames[i];
    Vector3d* out[2][3] = {{&f.l_shoulder, &f.l_elbow, &f.l_wrist}, {&f.r_shoulder, &f.r_elbow, &f.r_wrist}};
    for (int side = 0; side < 2; ++side) {
      const ArmDirections d = pose_at(plans[side].keys, t);
      const double out_sign = side == 0 ? 1.0 : -1.0;  // the left arm's "out" is the image's +x
      auto to_mp = [&](const Vector3d& local) { return Vector3d(out_sign * local(0), -local(1), -local(2)); };
      const Vector3d shoulder = (side == 0 ? l_shoulder : r_shoulder) + lift;
      const Vector3d elbow = shoulder + to_mp(body.upper_arm_m * d.upper);
      const Vector3d wrist = elbow + to_mp(body.forearm_m * d.fore);
      Vector3d tremor;
      for (int k = 0; k < 3; ++k) tremor(k) = tremor_m * std::sin(2 * std::numbers::pi * tremor_hz * t + phase[side](k));
      *out[side][0] = shoulder + noise[side * 3].sample(rng);
      *out[side][1] = elbow + 0.5 * tremor + noise[side * 3 + 1].sample(rng);
      *out[side][2] = wrist + tremor + noise[side * 3 + 2].sample(rng);
    }
  }
  return clip;
}

std::vector<MotionClip> synthesise_dataset(const std::vector<std::string>& classes, const SynthOptions& options) {
  if (options.demos_per_class < 1 || options.demos_per_class > 10000)
    throw std::invalid_argument("synthesiser: demos_per_class out of range");
  if (options.bodies.empty()) throw std::invalid_argument("synthesiser: no body sizes");
  std::vector<MotionClip> clips;
  for (const auto& name : classes) {
    for (int i = 0; i < options.demos_per_class; ++i) {
      const BodySize& body = options.bodies[static_cast<std::size_t>(i) % options.bodies.size()];
      const std::uint64_t seed = splitmix(options.seed ^ splitmix(fnv1a(name) + static_cast<std::uint64_t>(i)));
      MotionClip clip = synthesise_demo(name, body, seed, options.fps);
      char id[16];
      std::snprintf(id, sizeof id, "_%03d", i);
      clip.id = name + id;
      clips.push_back(std::move(clip));
    }
  }
  return clips;
}

}  // namespace startle::motion
