// Camera model, bearings, capture plan, normalised angular distance and cross-view merging.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/vision/angular_distance.hpp"
#include "core/vision/bearings.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/capture_plan.hpp"
#include "core/vision/view_merge.hpp"

using namespace startle::vision;


namespace {
Detection det(const std::string& object, float confidence, float x, float w = 40) {
  Detection d;
  d.label = object == "human" ? "person" : object;
  d.object = object;
  d.confidence = confidence;
  d.box = cv::Rect2f(x, 100, w, 80);
  return d;
}
}  // namespace

TEST(CameraModel, EdgesAreHalfTheFieldOfView) {
  const CameraModel cam;  // 640 x 480, 60.9 x 47.6 deg
  EXPECT_NEAR(cam.bearing_deg(320), 0, 1e-12);
  EXPECT_NEAR(cam.bearing_deg(0), 60.9 / 2, 1e-9);      // left edge: positive (to the left)
  EXPECT_NEAR(cam.bearing_deg(640), -60.9 / 2, 1e-9);
  EXPECT_NEAR(cam.elevation_deg(0), 47.6 / 2, 1e-9);     // top edge: up
  EXPECT_NEAR(cam.fx(), 320 / std::tan(60.9 / 2 * std::numbers::pi / 180), 1e-9);
  // Pinhole: tan(bearing) is linear in the pixel offset (independent check at a quarter width).
  EXPECT_NEAR(std::tan(cam.bearing_deg(160) * std::numbers::pi / 180), 0.5 * std::tan(60.9 / 2 * std::numbers::pi / 180), 1e-12);
  for (double b : {-25.0, -3.0, 0.0, 10.0, 30.0}) EXPECT_NEAR(cam.bearing_deg(cam.x_for_bearing(b)), b, 1e-9);
  const auto small = cam.with_size(320, 240);
  EXPECT_NEAR(small.bearing_deg(0), cam.bearing_deg(0), 1e-12);
  EXPECT_THROW(cam.with_size(0, 10), std::invalid_argument);
}

TEST(CapturePlan, ThreeViewsAroundTheSound) {
  const auto p = make_capture_plan(40);
  ASSERT_EQ(p.view_azimuths_deg.size(), 3u);
  EXPECT_DOUBLE_EQ(p.view_azimuths_deg[0], 40);
  EXPECT_DOUBLE_EQ(p.view_azimuths_deg[1], 25);
  EXPECT_DOUBLE_EQ(p.view_azimuths_deg[2], 55);
  EXPECT_DOUBLE_EQ(p.body_yaw_deg, 0);
  EXPECT_EQ(p.head_yaws_deg, p.view_azimuths_deg);
  // Behind the robot: the body turns, the head looks -15 / 0 / +15, and azimuths wrap.
  const auto back = make_capture_plan(175);
  EXPECT_DOUBLE_EQ(back.body_yaw_deg, 175);
  EXPECT_DOUBLE_EQ(back.view_azimuths_deg[2], -170);
  EXPECT_NEAR(back.head_yaws_deg[0], 0, 1e-12);
  EXPECT_NEAR(back.head_yaws_deg[1], -15, 1e-12);
  EXPECT_NEAR(back.head_yaws_deg[2], 15, 1e-12);
  EXPECT_DOUBLE_EQ(wrap_degrees(540), 180);
  EXPECT_DOUBLE_EQ(wrap_degrees(-180), 180);
  EXPECT_THROW(make_capture_plan(0, -1), std::invalid_argument);
}

TEST(Bearings, AzimuthIsCameraAzimuthPlusBoxBearing) {
  const CameraModel cam;
  const auto l = locate_detections({det("dog", 0.9f, 0, 0), det("human", 0.8f, 300, 40)}, cam, 20, 1);
  ASSERT_EQ(l.size(), 2u);
  EXPECT_NEAR(l[0].azimuth_deg, 20 + 60.9 / 2, 1e-9);  // a box at the left edge
  EXPECT_NEAR(l[1].azimuth_deg, 20, 1e-9);             // centred box
  EXPECT_EQ(l[1].view, 1);
  EXPECT_NEAR(l[1].elevation_deg, cam.elevation_deg(140), 1e-12);
  EXPECT_NEAR(locate_detections({det("dog", 1, 0, 0)}, cam, 170, 0)[0].azimuth_deg, 170 + 30.45 - 360, 1e-9);
}

TEST(AngularDistance, NormalisedOverTheCoveredSpan) {
  const CameraModel cam;
  const auto plan = make_capture_plan(-30);
  const double span = coverage_half_span_deg(plan, cam);
  EXPECT_NEAR(span, 15 + 60.9 / 2, 1e-12);
  EXPECT_DOUBLE_EQ(normalised_angular_distance(-30, -30, span), 0);
  EXPECT_NEAR(normalised_angular_distance(-30 + span / 2, -30, span), 0.5, 1e-12);
  EXPECT_NEAR(normalised_angular_distance(-30 - span, -30, span), 1, 1e-12);
  EXPECT_DOUBLE_EQ(normalised_angular_distance(150, -30, span), 1);  // clamped
  // Across the +-180 seam the short way round counts.
  EXPECT_NEAR(normalised_angular_distance(-175, 175, 20), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(angular_difference_deg(10, 350), 20);
  EXPECT_DOUBLE_EQ(normalised_angular_distance(40, 30, 40), 0.25);
  EXPECT_DOUBLE_EQ(normalised_angular_distance(20, 30, 40), 0.25);
  EXPECT_DOUBLE_EQ(normalised_angular_distance(175, -175, 40), 0.25);
  EXPECT_THROW(normalised_angular_distance(0, 0, 0), std::invalid_argument);
  // Anything a view can see lies within the span: both image edges of the outer views give <= 1.
  for (std::size_t v = 0; v < 3; ++v)
    for (double x : {0.0, 640.0}) {
      const double az = plan.view_azimuths_deg[v] + cam.bearing_deg(x);
      EXPECT_LE(normalised_angular_distance(az, plan.sound_azimuth_deg, span), 1 + 1e-12);
    }
  EXPECT_THROW(normalised_angular_distance(0, 0, 0), std::invalid_argument);
}

TEST(ViewMerge, SameObjectInOverlappingViewsKeepsTheMoreConfident) {
  const CameraModel cam;
  const auto plan = make_capture_plan(0);
  // A dog at azimuth +5 deg seen in view 0 (camera 0) and view 2 (camera +15), a second dog at
  // -40 only in view 1, and a human at +5 in view 0.
  auto at = [&](const std::string& obj, float conf, double azimuth, int view) {
    const double x = cam.x_for_bearing(azimuth - plan.view_azimuths_deg[static_cast<std::size_t>(view)]);
    return locate_detections({det(obj, conf, static_cast<float>(x - 20), 40)}, cam, plan.view_azimuths_deg[static_cast<std::size_t>(view)], view)[0];
  };
  const std::vector<LocatedDetection> all{at("dog", 0.6f, 5, 0), at("dog", 0.8f, 6, 2), at("dog", 0.7f, -40, 1),
                                          at("human", 0.5f, 5, 0)};
  EXPECT_NEAR(all[1].azimuth_deg, 6, 1e-4);
  const auto merged = merge_views(all, 4);
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_FLOAT_EQ(merged[0].detection.confidence, 0.8f);
  EXPECT_EQ(merged[0].view, 2);
  EXPECT_EQ(merged[1].detection.object, "dog");
  EXPECT_NEAR(merged[1].azimuth_deg, -40, 1e-4);
  EXPECT_EQ(merged[2].detection.object, "human");
  // Tighter than the 1 deg gap: both dogs stay. Two dogs in the same view are never merged.
  EXPECT_EQ(merge_views(all, 0.5).size(), 4u);
  EXPECT_EQ(merge_views({at("dog", 0.6f, 5, 0), at("dog", 0.5f, 6, 0)}, 4).size(), 2u);
}
