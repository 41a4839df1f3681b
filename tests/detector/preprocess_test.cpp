// Letterbox geometry (Ultralytics rules), the inverse box map, and blob normalisation.
#include <gtest/gtest.h>

#include "models/detector/preprocess.hpp"

using namespace startle::detector;

TEST(Letterbox, DogJpgSizeTo640IsCentred) {
  const cv::Mat img(576, 768, CV_8UC3, cv::Scalar(10, 20, 30));
  InputTransform t;
  const cv::Mat out = letterbox(img, {640, 640}, 114, true, t);
  ASSERT_EQ(out.size(), cv::Size(640, 640));
  EXPECT_DOUBLE_EQ(t.scale_x, 640.0 / 768);
  EXPECT_DOUBLE_EQ(t.pad_x, 0);
  EXPECT_DOUBLE_EQ(t.pad_y, 80);  // (640 - 480) / 2
  EXPECT_EQ(out.at<cv::Vec3b>(79, 320), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(out.at<cv::Vec3b>(80, 320), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(out.at<cv::Vec3b>(559, 320), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(out.at<cv::Vec3b>(560, 320), cv::Vec3b(114, 114, 114));
}

TEST(Letterbox, OddPaddingSplitsLikeUltralytics) {
  const cv::Mat img(101, 200, CV_8UC3, cv::Scalar::all(0));
  InputTransform t;
  letterbox(img, {320, 320}, 114, true, t);
  // new height round(101 * 1.6) = 162, padding 158 -> 79 / 79; width 320.
  EXPECT_DOUBLE_EQ(t.pad_y, 79);
  const cv::Mat img2(100, 203, CV_8UC3, cv::Scalar::all(0));
  letterbox(img2, {64, 64}, 114, true, t);
  // new height round(100 * 64/203) = 32 -> padding 32 split 16/16
  EXPECT_DOUBLE_EQ(t.pad_y, 16);
  letterbox(img2, {64, 64}, 114, false, t);
  EXPECT_DOUBLE_EQ(t.pad_y, 0);
}

TEST(InputTransform, RoundTripsBoxes) {
  InputTransform t;
  t.scale_x = 0.5;
  t.scale_y = 0.25;
  t.pad_x = 3;
  t.pad_y = 7;
  const cv::Rect2f orig(40, 80, 20, 40);
  const cv::Rect2f in(static_cast<float>(orig.x * t.scale_x + t.pad_x), static_cast<float>(orig.y * t.scale_y + t.pad_y),
                      static_cast<float>(orig.width * t.scale_x), static_cast<float>(orig.height * t.scale_y));
  const auto back = t.to_original(in);
  EXPECT_NEAR(back.x, orig.x, 1e-4);
  EXPECT_NEAR(back.y, orig.y, 1e-4);
  EXPECT_NEAR(back.width, orig.width, 1e-4);
  EXPECT_NEAR(back.height, orig.height, 1e-4);
}

TEST(MakeBlob, AppliesChannelOrderMeanAndStd) {
  cv::Mat img(2, 3, CV_8UC3, cv::Scalar(10, 20, 30));  // B, G, R
  img.at<cv::Vec3b>(1, 2) = cv::Vec3b(255, 0, 128);
  const cv::Mat rgb = make_blob(img, true, {0, 0, 0}, {255, 255, 255});
  ASSERT_EQ(rgb.dims, 4);
  EXPECT_EQ(rgb.size[1], 3);
  EXPECT_EQ(rgb.size[2], 2);
  EXPECT_EQ(rgb.size[3], 3);
  const float* p = rgb.ptr<float>();
  EXPECT_FLOAT_EQ(p[0], 30.f / 255);           // R plane first
  EXPECT_FLOAT_EQ(p[6 + 0], 20.f / 255);       // G
  EXPECT_FLOAT_EQ(p[12 + 5], 255.f / 255);     // B of pixel (1,2)
  EXPECT_FLOAT_EQ(p[5], 128.f / 255);          // R of pixel (1,2)
  const cv::Mat bgr = make_blob(img, false, {1, 2, 3}, {2, 4, 8});
  const float* q = bgr.ptr<float>();
  EXPECT_FLOAT_EQ(q[0], (10.f - 1) / 2);
  EXPECT_FLOAT_EQ(q[6], (20.f - 2) / 4);
  EXPECT_FLOAT_EQ(q[12], (30.f - 3) / 8);
}
