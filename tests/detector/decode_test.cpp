// Each format's decoder on hand-made output tensors with known boxes, and shape mismatches.
#include <gtest/gtest.h>

#include <cmath>

#include "models/detector/decode.hpp"
#include "models/detector/detector.hpp"

using namespace startle::detector;

namespace {

DetectorSpec spec_with(ModelFormat f, int classes, int size = 64) {
  DetectorSpec s = default_spec(f);
  s.input_width = s.input_height = size;
  for (int i = 0; i < classes; ++i) s.class_names.push_back("c" + std::to_string(i));
  return s;
}

cv::Mat tensor(std::vector<int> shape) { return cv::Mat(static_cast<int>(shape.size()), shape.data(), CV_32F, cv::Scalar(0)); }

float logit(float p) { return std::log(p / (1 - p)); }

}  // namespace

TEST(DecodeYolov5, ScoreIsObjectnessTimesClass) {
  auto s = spec_with(ModelFormat::yolov5, 3);
  cv::Mat out = tensor({1, 4, 8});
  float* r = out.ptr<float>();
  const float row0[] = {32, 20, 10, 8, 0.9f, 0.1f, 0.8f, 0.2f};
  const float row1[] = {5, 5, 4, 4, 0.2f, 0.9f, 0, 0};  // 0.18 < threshold
  std::copy(row0, row0 + 8, r);
  std::copy(row1, row1 + 8, r + 8);
  const auto c = decode_outputs(s, {out}, 0.25f);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].class_id, 1);
  EXPECT_NEAR(c[0].score, 0.72f, 1e-6);
  EXPECT_FLOAT_EQ(c[0].box.x, 27);
  EXPECT_FLOAT_EQ(c[0].box.y, 16);
  EXPECT_FLOAT_EQ(c[0].box.width, 10);
  EXPECT_FLOAT_EQ(c[0].box.height, 8);
  EXPECT_THROW(decode_outputs(spec_with(ModelFormat::yolov5, 80), {out}, 0.25f), DetectorError);
}

TEST(DecodeYolov8, ReadsChannelMajorLayout) {
  auto s = spec_with(ModelFormat::yolov8, 2);
  cv::Mat out = tensor({1, 6, 3});  // (4 + 2) x N
  float* d = out.ptr<float>();
  const int n = 3;
  d[0 * n + 2] = 40, d[1 * n + 2] = 30, d[2 * n + 2] = 20, d[3 * n + 2] = 10;
  d[4 * n + 2] = 0.3f, d[5 * n + 2] = 0.6f;
  const auto c = decode_outputs(s, {out}, 0.5f);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].class_id, 1);
  EXPECT_FLOAT_EQ(c[0].score, 0.6f);
  EXPECT_FLOAT_EQ(c[0].box.x, 30);
  EXPECT_FLOAT_EQ(c[0].box.y, 25);
  // A YOLOv5-shaped tensor is not YOLOv8.
  EXPECT_THROW(decode_outputs(s, {tensor({1, 3, 7})}, 0.5f), DetectorError);
}

TEST(DecodeDarknet, ScalesNormalisedBoxesToInput) {
  auto s = spec_with(ModelFormat::darknet, 2, 100);
  cv::Mat a = tensor({2, 7}), b = tensor({1, 7});
  const float row[] = {0.5f, 0.25f, 0.2f, 0.1f, 0.9f, 0.1f, 0.85f};
  std::copy(row, row + 7, a.ptr<float>(1));
  const auto c = decode_outputs(s, {a, b}, 0.5f);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].class_id, 1);
  EXPECT_FLOAT_EQ(c[0].box.x, 40);
  EXPECT_FLOAT_EQ(c[0].box.y, 20);
  EXPECT_FLOAT_EQ(c[0].box.width, 20);
  EXPECT_THROW(decode_outputs(s, {tensor({2, 8})}, 0.5f), DetectorError);
}

TEST(DecodeFastestDet, UsesTanhOffsetsAndSigmoidSizes) {
  auto s = spec_with(ModelFormat::fastestdet, 1, 40);
  cv::Mat out = tensor({1, 6, 2, 2});
  float* d = out.ptr<float>();
  const int plane = 4, cell = 3;  // y = 1, x = 1
  d[0 * plane + cell] = 0.8f;
  d[1 * plane + cell] = std::atanh(0.5f);  // x offset 0.5 cell
  d[2 * plane + cell] = 0;
  d[3 * plane + cell] = logit(0.25f);  // width a quarter of the image
  d[4 * plane + cell] = logit(0.5f);
  d[5 * plane + cell] = 0.5f;
  const auto c = decode_outputs(s, {out}, 0.3f);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].score, std::pow(0.8f, 0.6f) * std::pow(0.5f, 0.4f), 1e-5);
  EXPECT_NEAR(c[0].box.x + c[0].box.width / 2, (1 + 0.5f) / 2 * 40, 1e-3);
  EXPECT_NEAR(c[0].box.y + c[0].box.height / 2, 0.5f * 40, 1e-3);
  EXPECT_NEAR(c[0].box.width, 10, 1e-3);
  EXPECT_NEAR(c[0].box.height, 20, 1e-3);
}

TEST(DecodeNanodet, DistributionRegressionAroundCellCentres) {
  auto s = spec_with(ModelFormat::nanodet, 2, 32);
  s.strides = {16, 32};
  s.reg_max = 3;  // 4 bins per side
  const int bins = 4;
  cv::Mat cls16 = tensor({1, 4, 2}), reg16 = tensor({1, 4, 16}), cls32 = tensor({1, 1, 2}), reg32 = tensor({1, 1, 16});
  // Cell (x=1, y=0) at stride 16: centre (24, 8). Bins as one-hot-ish logits: left 1, top 0, right 2,
  // bottom uniform (mean 1.5).
  cls16.ptr<float>()[1 * 2 + 1] = 0.9f;
  float* r = reg16.ptr<float>() + 1 * 16;
  r[0 * bins + 1] = 50;
  r[1 * bins + 0] = 50;
  r[2 * bins + 2] = 50;
  const auto c = decode_outputs(s, {cls32, reg16, reg32, cls16}, 0.5f);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].class_id, 1);
  EXPECT_NEAR(c[0].box.x, 24 - 16, 1e-3);
  EXPECT_NEAR(c[0].box.y, 8 - 0, 1e-3);
  EXPECT_NEAR(c[0].box.x + c[0].box.width, 24 + 32, 1e-3);
  EXPECT_NEAR(c[0].box.y + c[0].box.height, 8 + 1.5 * 16, 1e-3);
  // A missing stride, or a YOLO tensor, is an error.
  EXPECT_THROW(decode_outputs(s, {cls16, reg16}, 0.5f), DetectorError);
  EXPECT_THROW(decode_outputs(s, {tensor({1, 10, 85})}, 0.5f), DetectorError);
}

TEST(DecodeNanodet, EveryClassAboveTheThresholdIsACandidateOfItsOwn) {
  auto s = spec_with(ModelFormat::nanodet, 3, 32);
  s.strides = {32};
  s.reg_max = 3;
  cv::Mat cls = tensor({1, 1, 3}), reg = tensor({1, 1, 16});
  // One cell: class 0 at 0.56 ("cat"), class 2 at 0.31 ("dog"), class 1 below the threshold.
  cls.ptr<float>()[0] = 0.56f;
  cls.ptr<float>()[1] = 0.2f;
  cls.ptr<float>()[2] = 0.31f;
  const auto c = decode_outputs(s, {cls, reg}, 0.3f);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].class_id, 0);
  EXPECT_FLOAT_EQ(c[0].score, 0.56f);
  EXPECT_EQ(c[1].class_id, 2);
  EXPECT_FLOAT_EQ(c[1].score, 0.31f);
  EXPECT_EQ(c[0].box, c[1].box);  // the cell's one box
  EXPECT_TRUE(decode_outputs(s, {cls, reg}, 0.6f).empty());
}
