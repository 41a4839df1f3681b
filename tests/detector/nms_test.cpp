// Class-wise NMS against two independent computations: OpenCV's class-agnostic NMSBoxes on boxes
// shifted apart per class, and the defining properties of greedy NMS checked by brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/dnn.hpp>
#include <random>

#include "models/detector/nms.hpp"

using startle::detector::Candidate;
using startle::detector::classwise_nms;
using startle::detector::iou;
using startle::detector::suppress_cross_class;
using startle::detector::yield_to_base_classes;

namespace {

std::vector<Candidate> random_candidates(std::mt19937& rng, int n, int classes) {
  std::uniform_real_distribution<float> pos(0, 100), size(5, 40), score(0.05f, 1.f);
  std::uniform_int_distribution<int> cls(0, classes - 1);
  std::vector<Candidate> c;
  for (int i = 0; i < n; ++i) c.push_back({cv::Rect2f(pos(rng), pos(rng), size(rng), size(rng)), score(rng), cls(rng)});
  return c;
}

}  // namespace

TEST(Iou, KnownValues) {
  EXPECT_FLOAT_EQ(iou({0, 0, 10, 10}, {0, 0, 10, 10}), 1.f);
  EXPECT_FLOAT_EQ(iou({0, 0, 10, 10}, {5, 0, 10, 10}), 50.f / 150.f);
  EXPECT_FLOAT_EQ(iou({0, 0, 10, 10}, {20, 20, 5, 5}), 0.f);
  EXPECT_FLOAT_EQ(iou({0, 0, 0, 0}, {0, 0, 0, 0}), 0.f);
}

TEST(ClasswiseNms, MatchesOpenCvWithClassOffsets) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const auto c = random_candidates(rng, 1 + trial % 60, 1 + trial % 4);
    const float thr = 0.2f + 0.05f * (trial % 10);
    auto mine = classwise_nms(c, thr);
    // Shifting each class far away makes class-agnostic NMS class-wise.
    std::vector<cv::Rect2d> boxes;
    std::vector<float> scores;
    for (const auto& k : c) {
      boxes.emplace_back(k.box.x + 10000.0 * k.class_id, k.box.y, k.box.width, k.box.height);
      scores.push_back(k.score);
    }
    std::vector<int> ref;
    cv::dnn::NMSBoxes(boxes, scores, 0.f, thr, ref);
    std::sort(mine.begin(), mine.end());
    std::sort(ref.begin(), ref.end());
    ASSERT_EQ(mine, ref) << "trial " << trial;
  }
}

TEST(ClasswiseNms, SatisfiesGreedyDefinitionByBruteForce) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    const auto c = random_candidates(rng, 40, 3);
    const float thr = 0.4f;
    const auto kept = classwise_nms(c, thr);
    std::vector<bool> is_kept(c.size(), false);
    for (int k : kept) is_kept[static_cast<std::size_t>(k)] = true;
    for (std::size_t i = 0; i < c.size(); ++i) {
      // Kept boxes: no higher-scored kept box of the same class overlaps them.
      // Dropped boxes: some higher-scored kept box of the same class does.
      bool covered = false;
      for (std::size_t j = 0; j < c.size(); ++j)
        if (j != i && is_kept[j] && c[j].class_id == c[i].class_id && c[j].score > c[i].score && iou(c[j].box, c[i].box) > thr)
          covered = true;
      EXPECT_EQ(is_kept[i], !covered) << "trial " << trial << " box " << i;
    }
    for (std::size_t k = 1; k < kept.size(); ++k) EXPECT_GE(c[kept[k - 1]].score, c[kept[k]].score);
  }
}

TEST(ClasswiseNms, KeepsOverlappingBoxesOfDifferentClassesAndHonoursMaxKeep) {
  const std::vector<Candidate> c{{{0, 0, 10, 10}, 0.9f, 0}, {{0, 0, 10, 10}, 0.8f, 1}, {{1, 0, 10, 10}, 0.7f, 0}};
  EXPECT_EQ(classwise_nms(c, 0.5f), (std::vector<int>{0, 1}));
  EXPECT_EQ(classwise_nms(c, 0.5f, 1), (std::vector<int>{0}));
}

TEST(CrossClassSuppression, DropsTheWeakerClassOnTheSameBox) {
  // A horse also scored as cow on (almost) the same box, and a dog elsewhere.
  const std::vector<Candidate> c{{{0, 0, 100, 80}, 0.52f, 17}, {{1, 1, 99, 79}, 0.49f, 19}, {{200, 0, 50, 50}, 0.45f, 16}};
  const auto kept = classwise_nms(c, 0.45f);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_EQ(suppress_cross_class(c, kept, 0.8f), (std::vector<int>{0, 2}));
  EXPECT_EQ(suppress_cross_class(c, kept, 0.99f), kept);
}

TEST(YieldToBaseClasses, AHeadBoxGivesWayOnlyToAnAtLeastAsConfidentBaseBoxOverlappingIt) {
  // Base classes 0..1 (COCO's), 2 = window from a trained head.
  const std::vector<Candidate> c = {
      {cv::Rect2f(0, 0, 100, 200), 0.74f, 0},    // person
      {cv::Rect2f(5, 10, 95, 190), 0.59f, 2},    // "window" on the person: dropped
      {cv::Rect2f(300, 0, 100, 100), 0.80f, 2},  // a window nothing covers: kept
      {cv::Rect2f(300, 0, 100, 100), 0.50f, 1},  // a weaker base box on it does not remove it
      {cv::Rect2f(0, 0, 100, 200), 0.90f, 2},    // a window more confident than the person: kept
  };
  const std::vector<int> kept = {4, 2, 0, 1, 3};
  EXPECT_EQ(yield_to_base_classes(c, kept, 2, 0.45f), (std::vector<int>{4, 2, 0, 3}));
  EXPECT_EQ(yield_to_base_classes(c, kept, 2, 0.95f), kept) << "overlap below the threshold";
  EXPECT_EQ(yield_to_base_classes(c, kept, 3, 0.45f), kept) << "no added classes";
}
