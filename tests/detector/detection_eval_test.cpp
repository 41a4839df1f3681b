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
  EXPECT_DOUBLE_EQ(m.per_class.at("dog").ap50, 0.0);
  EXPECT_EQ(m.per_class.at("dog").n, 1);
  EXPECT_DOUBLE_EQ(m.map50, 0.5);
  EXPECT_DOUBLE_EQ(evaluate_detections({}, found).map50, 0.0);
}

TEST(DetectionEval, AClassIsScoredOnlyOnImagesThatLabelIt) {
  // Image 0 labels doors only, image 1 doors and windows. The window found in image 0 is not a
  // false positive (nobody labelled its windows); the one found in image 1 where no window is
  // labelled is. Windows: ranked 0.9 (image 0, masked), 0.8 (image 1, TP), 0.7 (image 1, FP):
  // p = 1 at r = 1 → AP50 1. Unmasked, 0.9 is an FP first: p = 1/2 at r = 1 → AP50 0.5.
  const std::vector<LabelledBox> truth{box(0, "door", 0, 0, 10, 20), box(1, "door", 30, 0, 10, 20), box(1, "window", 0, 0, 10, 10)};
  const std::vector<LabelledBox> found{box(0, "door", 0, 0, 10, 20, 0.9f), box(0, "window", 50, 50, 10, 10, 0.9f),
                                       box(1, "window", 0, 0, 10, 10, 0.8f), box(1, "window", 60, 60, 10, 10, 0.7f)};
  const LabelsClass labels = [](int image, const std::string& label) { return label == "door" || image == 1; };
  const auto masked = evaluate_detections(truth, found, labels, 2);
  EXPECT_DOUBLE_EQ(masked.per_class.at("window").ap50, 1.0);
  EXPECT_EQ(masked.per_class.at("window").images, 1);
  EXPECT_EQ(masked.per_class.at("window").n, 1);
  // Doors: two labelled, one found (image 0) → AP50 51/101 on both images.
  EXPECT_NEAR(masked.per_class.at("door").ap50, 51.0 / 101.0, 1e-12);
  EXPECT_EQ(masked.per_class.at("door").images, 2);
  const auto unmasked = evaluate_detections(truth, found);
  EXPECT_NEAR(unmasked.per_class.at("window").ap50, 0.5, 1e-12);
  EXPECT_EQ(unmasked.per_class.at("window").images, 2);
  // A window labelled only on an image that does not label windows is not truth at all.
  const auto none = evaluate_detections({box(0, "window", 0, 0, 10, 10)}, found, labels, 2);
  EXPECT_EQ(none.classes, 0);
}
