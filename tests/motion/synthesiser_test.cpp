// The demonstration synthesiser: seven classes, 40 demos from ≥ 2 body sizes, human timing,
// constant-ish bone lengths (noise aside), determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "models/motion/arm_features.hpp"
#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/post_process.hpp"

namespace startle::motion {
namespace {

TEST(MotionSynthesiser, DatasetShape) {
  const auto& classes = synthesiser_classes();
  ASSERT_EQ(classes.size(), 7u);
  SynthOptions o;
  const auto clips = synthesise_dataset(classes, o);
  ASSERT_EQ(clips.size(), 7u * 40u);
  std::set<std::string> ids, subjects;
  for (const auto& c : clips) {
    ids.insert(c.id);
    subjects.insert(c.subject);
    EXPECT_GE(c.duration_s(), 4.0 - 1e-9) << c.id;
    EXPECT_LE(c.duration_s(), 7.0 + 1e-9) << c.id;
  }
  EXPECT_EQ(ids.size(), clips.size());
  EXPECT_GE(subjects.size(), 2u);
}

TEST(MotionSynthesiser, BodySizesAndTiming) {
  for (const auto& body : default_bodies()) {
    for (const auto& name : synthesiser_classes()) {
      const MotionClip c = synthesise_demo(name, body, 42, 30);
      const Eigen::MatrixXd coords = sequence_coords(c.frames);
      const Eigen::Vector2d len = median_bone_lengths(coords);
      // Tracker noise (≈ 4–8 mm) on both ends of a bone leaves the median close to the truth.
      EXPECT_NEAR(len(0), body.upper_arm_m, 0.015) << name;
      EXPECT_NEAR(len(1), body.forearm_m, 0.015) << name;
      // The lead wrist moves: its largest displacement from the start pose is reached after the
      // ≈100 ms onset, and 80 % of it within the first second (peak 300–600 ms).
      double best = 0;
      Eigen::Index best_at = 0;
      std::vector<double> disp;
      for (Eigen::Index i = 0; i < coords.cols(); ++i) {
        const double d = std::max((coords.block<3, 1>(3, i) - coords.block<3, 1>(3, 0)).norm(),
                                  (coords.block<3, 1>(9, i) - coords.block<3, 1>(9, 0)).norm());
        disp.push_back(d);
        if (d > best) best = d, best_at = i;
      }
      EXPECT_GT(best, 0.15) << name;
      const auto reach = std::find_if(disp.begin(), disp.end(), [&](double d) { return d >= 0.8 * best; }) - disp.begin();
      EXPECT_GT(reach / 30.0, 0.1) << name;
      EXPECT_LT(reach / 30.0, 1.0) << name;
      EXPECT_GT(best_at, 0);
    }
  }
}

TEST(MotionSynthesiser, DeterministicAndVaried) {
  const BodySize body = default_bodies().front();
  const MotionClip a = synthesise_demo("cover_ears", body, 7, 30), b = synthesise_demo("cover_ears", body, 7, 30);
  const MotionClip c = synthesise_demo("cover_ears", body, 8, 30);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) EXPECT_EQ(a.frames[i].l_wrist, b.frames[i].l_wrist);
  EXPECT_TRUE(a.frames.size() != c.frames.size() || (a.frames[20].l_wrist - c.frames[20].l_wrist).norm() > 1e-3);
  EXPECT_THROW(synthesise_demo("juggling", body, 1, 30), std::invalid_argument);
}

}  // namespace
}  // namespace startle::motion
