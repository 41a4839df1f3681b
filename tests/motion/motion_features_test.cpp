// Kinematic features of a motion clip, checked on a hand-made clip whose wrist swings forward on
// a circle about a fixed elbow: its speed profile, onset, peak, symmetry, heights and elbow
// angles follow from the chosen angles by trigonometry, independently of the extractor's code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "models/motion/motion_features.hpp"

namespace startle::motion {
namespace {

constexpr double kFps = 30.0, kUpper = 0.3, kFore = 0.2, kArm = kUpper + kFore;

// Per-frame forearm angle φ (rad) from the hanging pose toward the front: still, a swing with one
// fastest frame pair, then a slow drift.
std::vector<double> swing_angles() {
  std::vector<double> inc(120, 0.0);
  const double swing[] = {0.05, 0.05, 0.05, 0.1, 0.15, 0.25, 0.1, 0.05, 0.05};
  for (int i = 0; i < 9; ++i) inc[static_cast<std::size_t>(11 + i)] = swing[i];
  for (std::size_t i = 20; i < inc.size(); ++i) inc[i] = 0.01;
  std::vector<double> phi(inc.size(), 0.0);
  for (std::size_t i = 1; i < phi.size(); ++i) phi[i] = phi[i - 1] + inc[i];
  return phi;
}

// Forearm of one arm at angle φ, relative to its elbow (MediaPipe: y down, z toward the back).
Eigen::Vector3d forearm(double phi) { return {0.0, kFore * std::cos(phi), -kFore * std::sin(phi)}; }

MotionClip swing_clip(bool left_moves) {
  MotionClip c;
  c.id = "swing";
  c.fps = kFps;
  const auto phi = swing_angles();
  for (double p : phi) {
    kinematics::HumanArmFrame f;
    f.l_shoulder = {0.2, -0.5, 0.0};
    f.r_shoulder = {-0.2, -0.5, 0.0};
    f.l_elbow = f.l_shoulder + Eigen::Vector3d(0, kUpper, 0);
    f.r_elbow = f.r_shoulder + Eigen::Vector3d(0, kUpper, 0);
    f.r_wrist = f.r_elbow + forearm(p);
    f.l_wrist = f.l_elbow + forearm(left_moves ? p : 0.0);
    c.frames.push_back(f);
  }
  return c;
}

KinematicFeatureOptions exact_options() {
  KinematicFeatureOptions o;
  o.fps = kFps;            // no resampling
  o.smooth_sigma_s = 0.0;  // no smoothing: the hand computation sees the raw frames
  o.window_s = 2.5;
  return o;
}

double feature(const Eigen::VectorXd& f, const std::string& name) {
  const auto& names = kinematic_feature_names();
  const auto it = std::find(names.begin(), names.end(), name);
  EXPECT_NE(it, names.end()) << name;
  return f(it - names.begin());
}

// Speed (arm lengths / s) of a wrist on the circle from the chord between neighbouring frames.
std::vector<double> hand_speeds(const std::vector<double>& phi) {
  std::vector<double> s(phi.size());
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, phi.size() - 1);
    s[i] = 2 * kFore * std::sin(std::abs(phi[b] - phi[a]) / 2) * kFps / double(b - a) / kArm;
  }
  return s;
}

TEST(MotionFeatures, HandMadeSymmetricSwing) {
  const auto phi = swing_angles();
  const auto speed = hand_speeds(phi);
  const std::size_t peak = static_cast<std::size_t>(std::max_element(speed.begin(), speed.end()) - speed.begin());
  std::size_t onset = 0;
  while (speed[onset] < 0.2 * speed[peak]) ++onset;
  // The angles above were chosen so the peak is frame 15 (0.15 + 0.25 rad between frames 14 and
  // 16) and the onset frame 11 (0.1 rad between 10 and 12, the first pair above a fifth of 0.4).
  ASSERT_EQ(peak, 15u);
  ASSERT_EQ(onset, 11u);

  const auto f = kinematic_features(swing_clip(true), exact_options());
  ASSERT_TRUE(f.has_value());
  ASSERT_EQ(f->size(), static_cast<Eigen::Index>(kinematic_feature_names().size()));
  EXPECT_NEAR(feature(*f, "log_peak_wrist_speed"), std::log(speed[peak] + 1e-3), 1e-9);
  EXPECT_NEAR(feature(*f, "time_to_peak_s"), double(peak - onset) / kFps, 1e-12);
  EXPECT_NEAR(feature(*f, "wrist_mirror_distance"), 0.0, 1e-12);
  EXPECT_NEAR(feature(*f, "wrist_speed_correlation"), 1.0, 1e-12);
  EXPECT_NEAR(feature(*f, "elbow_height_mean"), -kUpper / kArm, 1e-12);
  // Window = frames 11 … 11 + 75; wrist height = −(upper + fore·cos φ) / arm at its start and end.
  EXPECT_NEAR(feature(*f, "wrist_height_t0"), -(kUpper + kFore * std::cos(phi[onset])) / kArm, 1e-12);
  EXPECT_NEAR(feature(*f, "wrist_height_t100"), -(kUpper + kFore * std::cos(phi[onset + 75])) / kArm, 1e-12);
  const double reach_end = Eigen::Vector3d(0, kUpper + kFore * std::cos(phi[onset + 75]), -kFore * std::sin(phi[onset + 75])).norm();
  EXPECT_NEAR(feature(*f, "wrist_reach_t100"), reach_end / kArm, 1e-12);
  // The forearm turns by φ from straight down, so the elbow opens to π − φ.
  double mean_angle = 0;
  for (std::size_t i = onset; i <= onset + 75; ++i) mean_angle += std::numbers::pi - phi[i];
  EXPECT_NEAR(feature(*f, "elbow_angle_mean"), mean_angle / 76, 1e-9);
}

TEST(MotionFeatures, OneArmSwingIsAsymmetric) {
  const auto phi = swing_angles();
  const auto f = kinematic_features(swing_clip(false), exact_options());
  ASSERT_TRUE(f.has_value());
  // The still left wrist mirrors onto the right's rest position: distance = chord from φ = 0.
  double mirror = 0;
  for (std::size_t i = 11; i <= 11 + 75; ++i) mirror += 2 * kFore * std::sin(phi[i] / 2) / kArm;
  EXPECT_NEAR(feature(*f, "wrist_mirror_distance"), mirror / 76, 1e-9);
  EXPECT_EQ(feature(*f, "wrist_speed_correlation"), 0.0);  // a still wrist: no evidence
  EXPECT_NEAR(feature(*f, "wrist_height_t0"), -0.5 * (2 * kUpper + kFore + kFore * std::cos(phi[11])) / kArm, 1e-12);
}

TEST(MotionFeatures, ScaleFreeAndWindowed) {
  MotionClip big = swing_clip(true);
  for (auto& fr : big.frames)
    for (Eigen::Vector3d* p : {&fr.l_shoulder, &fr.l_elbow, &fr.l_wrist, &fr.r_shoulder, &fr.r_elbow, &fr.r_wrist}) *p *= 1.3;
  const auto a = kinematic_features(swing_clip(true), exact_options()), b = kinematic_features(big, exact_options());
  ASSERT_TRUE(a && b);
  EXPECT_LT((*a - *b).cwiseAbs().maxCoeff(), 1e-9);  // a larger body doing the same posture

  KinematicFeatureOptions too_long = exact_options();
  too_long.window_s = 3.7;  // 11 + 111 frames > the clip's 120
  EXPECT_FALSE(kinematic_features(swing_clip(true), too_long).has_value());

  MotionClip still = swing_clip(true);
  for (auto& fr : still.frames) fr = still.frames.front();
  const auto s = kinematic_features(still, KinematicFeatureOptions{});
  ASSERT_TRUE(s.has_value());
  EXPECT_TRUE(s->allFinite());
  EXPECT_NEAR(feature(*s, "log_peak_wrist_speed"), std::log(1e-3), 1e-9);
}

TEST(MotionFeatures, TableSkipsShortClipsAndKeepsLabels) {
  MotionClip a = swing_clip(true), b = swing_clip(false);
  a.subject = "p1";
  a.fear_class = "Fear";
  b.frames.resize(40);  // 1.3 s: shorter than onset + window
  const auto t = kinematic_feature_table({a, b}, KinematicFeatureOptions{});
  EXPECT_EQ(t.rows.rows(), 1);
  EXPECT_EQ(t.skipped, 1u);
  EXPECT_EQ(t.subjects, std::vector<std::string>{"p1"});
  EXPECT_EQ(t.fear_classes, std::vector<std::string>{"Fear"});
}

}  // namespace
}  // namespace startle::motion
