// Metrics against hand-counted values, grouped folds (never split a recording), window placement
// and pooling of the front end.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "models/sound/eval/grouped_folds.hpp"
#include "models/sound/eval/metrics.hpp"
#include "models/sound/sound_frontend.hpp"

using namespace startle::sound;

TEST(SoundMetrics, HandCounted) {
  const std::vector<std::string> classes{"a", "b", "c"};
  std::vector<eval::Prediction> p{
      {0, {0.7f, 0.2f, 0.1f}, "s1", ""},  // a -> a
      {0, {0.2f, 0.5f, 0.3f}, "s1", ""},  // a -> b (top2 miss: a is last)
      {1, {0.1f, 0.8f, 0.1f}, "s2", ""},  // b -> b
      {2, {0.5f, 0.1f, 0.4f}, "s2", ""},  // c -> a (top2 hit)
  };
  p[1].probs = {0.1f, 0.5f, 0.4f};
  const auto m = eval::compute_metrics(classes, p);
  EXPECT_DOUBLE_EQ(m.accuracy, 0.5);
  EXPECT_DOUBLE_EQ(m.top2_accuracy, 0.75);
  EXPECT_EQ(m.confusion[0][1], 1);
  EXPECT_EQ(m.confusion[2][0], 1);
  EXPECT_DOUBLE_EQ(m.per_class[0].recall, 0.5);
  EXPECT_DOUBLE_EQ(m.per_class[0].precision, 0.5);
  EXPECT_DOUBLE_EQ(m.per_class[1].precision, 0.5);
  EXPECT_DOUBLE_EQ(m.per_class[2].recall, 0.0);
  EXPECT_EQ(m.per_class[2].n, 1);
  const auto j = eval::metrics_to_json(m);
  EXPECT_DOUBLE_EQ(j["per_source"]["s1"]["accuracy"].get<double>(), 0.5);
  EXPECT_EQ(j["per_class"]["b"]["n"].get<int>(), 1);
  EXPECT_THROW(eval::compute_metrics(classes, {{3, {1, 0, 0}, "", ""}}), std::invalid_argument);
}

TEST(SoundFolds, GroupsNeverSplitAndClassesSpread) {
  std::mt19937 rng(3);
  std::vector<int> labels;
  std::vector<std::string> groups;
  for (int c = 0; c < 4; ++c)
    for (int g = 0; g < 12; ++g) {
      const int takes = 1 + static_cast<int>(rng() % 3);
      for (int t = 0; t < takes; ++t) {
        labels.push_back(c);
        groups.push_back("c" + std::to_string(c) + "g" + std::to_string(g));
      }
    }
  labels.push_back(0);  // one big recording
  groups.push_back("big");
  for (int t = 0; t < 15; ++t) {
    labels.push_back(0);
    groups.push_back("big");
  }
  const auto fold = eval::grouped_folds(labels, groups, 5, 7);
  std::map<std::string, std::set<int>> folds_of_group;
  std::map<std::pair<int, int>, int> per_class_fold;
  for (std::size_t i = 0; i < fold.size(); ++i) {
    ASSERT_GE(fold[i], 0);
    ASSERT_LT(fold[i], 5);
    folds_of_group[groups[i]].insert(fold[i]);
    ++per_class_fold[{labels[i], fold[i]}];
  }
  for (const auto& [g, f] : folds_of_group) EXPECT_EQ(f.size(), 1u) << g;
  for (int c = 1; c < 4; ++c)
    for (int f = 0; f < 5; ++f) {
      const int n = per_class_fold[std::make_pair(c, f)];
      EXPECT_GE(n, 1) << "class " << c << " fold " << f;
    }
  EXPECT_EQ(fold, eval::grouped_folds(labels, groups, 5, 7));  // deterministic
  EXPECT_THROW(eval::grouped_folds(labels, groups, 1, 7), std::invalid_argument);
}

TEST(SoundFrontend, WindowsCoverTheClipEvenly) {
  FrontendConfig f;
  f.window_frames = 200;
  f.hop_frames = 150;
  EXPECT_EQ(window_starts(120, f), std::vector<int>{0});
  EXPECT_EQ(window_starts(200, f), std::vector<int>{0});
  EXPECT_EQ(window_starts(501, f), (std::vector<int>{0, 100, 201, 301}));  // 5 s: 301 frames of span need 3 hops
  for (int n : {201, 350, 351, 1000, 3001}) {
    const auto s = window_starts(n, f);
    EXPECT_EQ(s.front(), 0);
    EXPECT_EQ(s.back(), n - 200);
    for (std::size_t i = 1; i < s.size(); ++i) EXPECT_LE(s[i] - s[i - 1], 150);
  }
}

TEST(SoundFrontend, PeakReferencedPaddedAndPooled) {
  FrontendConfig f;
  f.mel.n_mels = 4;
  f.window_frames = 6;
  f.hop_frames = 3;
  Eigen::MatrixXf db = Eigen::MatrixXf::Constant(4, 3, -30.0f);
  db(1, 2) = -10.0f;  // the peak
  db(0, 0) = -200.0f; // below the floor
  const auto w = make_window(db, 0, f);
  ASSERT_EQ(w.values.size(), 24u);
  EXPECT_FLOAT_EQ(w.values[1 * 6 + 2], 0.0f);     // peak -> 0 dB
  EXPECT_FLOAT_EQ(w.values[2 * 6 + 1], -20.0f);   // -30 relative to -10
  EXPECT_FLOAT_EQ(w.values[0], -80.0f);           // floored
  EXPECT_FLOAT_EQ(w.values[3 * 6 + 5], -80.0f);   // padding
  // The same clip 20 dB louder gives the same window (level-independent).
  const auto louder = make_window((db.array() + 20.0f).matrix(), 0, f);
  EXPECT_EQ(louder.values, w.values);
  EXPECT_GT(louder.weight, 99.0 * w.weight);
  const auto pooled = pool_windows({{1.0f, 0.0f}, {0.0f, 1.0f}}, {3.0, 1.0});
  EXPECT_FLOAT_EQ(pooled[0], 0.75f);
  EXPECT_FLOAT_EQ(pooled[1], 0.25f);
}
