// COCO-style AP on hand-made cases whose answers are worked out by hand in the comments.
#include <gtest/gtest.h>

#include "models/detector/detection_eval.hpp"

using namespace startle::detector;

namespace {
LabelledBox box(int image, const char* label, float x, float y, float w, float h, float conf = 1) {
  return {image, label, cv::Rect2f(x, y, w, h), conf};
}
}  // namespace

TEST(DetectionEval, PerfectDetectionsScoreOne) {
  const std::vector<LabelledBox> truth{box(0, "dog", 0, 0, 10, 10), box(1, "human", 5, 5, 20, 30)};
  const std::vector<LabelledBox> found{box(0, "dog", 0, 0, 10, 10, 0.9f), box(1, "human", 5, 5, 20, 30, 0.8f)};
  const auto m = evaluate_detections(truth, found);
  EXPECT_DOUBLE_EQ(m.map50, 1.0);
  EXPECT_DOUBLE_EQ(m.map50_95, 1.0);
  EXPECT_EQ(m.classes, 2);
}

TEST(DetectionEval, OneMissHalvesRecall) {
  // Two dogs, one found exactly: precision 1 up to recall 0.5, then nothing. Of the 101 recall
  // points 0, 0.01, ..., 1 the first 51 get precision 1: AP = 51/101.
  const std::vector<LabelledBox> truth{box(0, "dog", 0, 0, 10, 10), box(0, "dog", 50, 50, 10, 10)};
  const std::vector<LabelledBox> found{box(0, "dog", 0, 0, 10, 10, 0.9f)};
  const auto m = evaluate_detections(truth, found);
  EXPECT_NEAR(m.map50, 51.0 / 101.0, 1e-12);
  EXPECT_NEAR(m.map50_95, 51.0 / 101.0, 1e-12);
}

TEST(DetectionEval, DuplicateIsAFalsePositive) {
  // Objects A, B. Ranked: A (TP, p=1, r=.5), A again (FP, p=.5, r=.5), B (TP, p=2/3, r=1).
  // Envelope: 1 for r <= .5 (51 points), 2/3 above (50 points): AP = (51 + 50 * 2/3) / 101.
  const std::vector<LabelledBox> truth{box(0, "door", 0, 0, 10, 10), box(0, "door", 50, 50, 10, 10)};
  const std::vector<LabelledBox> found{box(0, "door", 0, 0, 10, 10, 0.9f), box(0, "door", 0.5f, 0, 10, 10, 0.8f),
                                       box(0, "door", 50, 50, 10, 10, 0.7f)};
  const auto m = evaluate_detections(truth, found);
  EXPECT_NEAR(m.map50, (51.0 + 50.0 * 2.0 / 3.0) / 101.0, 1e-12);
}

TEST(DetectionEval, LooseBoxCountsOnlyAtLowIouThresholds) {
  // IoU 0.72: a hit for t = 0.50 ... 0.70 (5 of 10 thresholds), a miss above: mAP50-95 = 0.5.
  const std::vector<LabelledBox> truth{box(0, "tv", 0, 0, 10, 10)};
  const std::vector<LabelledBox> found{box(0, "tv", 0, 0, 10, 7.2f, 0.6f)};
  const auto m = evaluate_detections(truth, found);
  EXPECT_DOUBLE_EQ(m.map50, 1.0);
  EXPECT_NEAR(m.map50_95, 0.5, 1e-12);
}

TEST(DetectionEval, WrongImageOrClassDoesNotMatchAndEmptyClassesAreSkipped) {
  const std::vector<LabelledBox> truth{box(0, "dog", 0, 0, 10, 10), box(0, "human", 0, 0, 10, 10)};
  const std::vector<LabelledBox> found{box(1, "dog", 0, 0, 10, 10, 0.9f), box(0, "human", 0, 0, 10, 10, 0.9f),
                                       box(0, "window", 0, 0, 10, 10, 0.9f)};
  const auto m = evaluate_detections(truth, found);
  EXPECT_EQ(m.classes, 2);  // window has no ground truth: not averaged in
  EXPECT_DOUBLE_EQ(m.ap50.at("dog"), 0.0);
  EXPECT_DOUBLE_EQ(m.map50, 0.5);
  EXPECT_DOUBLE_EQ(evaluate_detections({}, found).map50, 0.0);
}
