// Motion clip format: round trip, clear errors for bad files, MediaPipe import, resampling.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "models/motion/motion_clip.hpp"
#include "tests/support/test_env.hpp"

namespace startle::motion {
namespace {

namespace fs = std::filesystem;

MotionClip ramp_clip(int n, double fps) {
  MotionClip c;
  c.id = "ramp";
  c.fps = fps;
  c.fear_class = "cover_head";
  c.subject = "s";
  c.source = "test";
  for (int i = 0; i < n; ++i) {
    kinematics::HumanArmFrame f;
    f.l_shoulder = {0.18, -0.5, 0};
    f.r_shoulder = {-0.18, -0.5, 0};
    f.l_elbow = {0.2, -0.2 + 0.01 * i, 0.01};
    f.l_wrist = {0.21, 0.05 + 0.01 * i, -0.02};
    f.r_elbow = {-0.2, -0.2, 0.001 * i};
    f.r_wrist = {-0.21, 0.05, -0.002 * i};
    c.frames.push_back(f);
  }
  return c;
}

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

TEST(MotionClip, RoundTrip) {
  const auto dir = test::scratch_dir("motion-clip-roundtrip");
  const MotionClip c = ramp_clip(10, 30);
  write_motion_clip(dir / "a.json", c);
  const MotionClip r = read_motion_clip(dir / "a.json");
  EXPECT_EQ(r.id, "ramp");
  EXPECT_EQ(r.fear_class, "cover_head");
  EXPECT_DOUBLE_EQ(r.fps, 30);
  ASSERT_EQ(r.frames.size(), 10u);
  EXPECT_NEAR((r.frames[7].l_wrist - c.frames[7].l_wrist).norm(), 0.0, 1e-4);
  EXPECT_NEAR((r.frames[9].r_wrist - c.frames[9].r_wrist).norm(), 0.0, 1e-4);
  const auto all = read_motion_dir(dir);
  EXPECT_EQ(all.size(), 1u);
}

TEST(MotionClip, BadFilesGiveClearErrors) {
  const auto dir = test::scratch_dir("motion-clip-bad");
  EXPECT_THROW(read_motion_clip(dir / "missing.json"), MotionDataError);
  write_text(dir / "a.json", "{not json");
  EXPECT_THROW(read_motion_clip(dir / "a.json"), MotionDataError);
  write_text(dir / "b.json", R"({"format":"startle.motion_clip","version":1,"fps":30,"frames":[[1,2,3]]})");
  EXPECT_THROW(read_motion_clip(dir / "b.json"), MotionDataError);
  write_text(dir / "c.json", R"({"format":"startle.motion_clip","version":1,"fps":-3,"frames":[]})");
  EXPECT_THROW(read_motion_clip(dir / "c.json"), MotionDataError);
  write_text(dir / "d.json", R"({"format":"startle.motion_clip","version":1,"fps":30,"frames":[]})");
  EXPECT_THROW(read_motion_clip(dir / "d.json"), MotionDataError);
  write_text(dir / "e.json", R"({"format":"other","version":1})");
  EXPECT_THROW(read_motion_clip(dir / "e.json"), MotionDataError);
  EXPECT_THROW(read_motion_dir(dir / "nope"), MotionDataError);
}

nlohmann::json mediapipe_frame(double y_offset, double vis) {
  nlohmann::json lm = nlohmann::json::array();
  for (int i = 0; i < 33; ++i) lm.push_back({{"x", 0.01 * i}, {"y", y_offset - 0.02 * i}, {"z", 0.1}, {"visibility", vis}});
  return {{"pose_world_landmarks", lm}};
}

TEST(MotionClip, MediaPipeImportInterpolatesInvisibleLandmarks) {
  const auto dir = test::scratch_dir("motion-clip-mediapipe");
  nlohmann::json doc{{"fps", 30}, {"frames", {mediapipe_frame(0.0, 0.9), mediapipe_frame(0.5, 0.1), mediapipe_frame(1.0, 0.9),
                                              nlohmann::json::object()}}};
  // The fourth frame has no detection at all; a list-of-arrays frame form is accepted too.
  nlohmann::json arrays = nlohmann::json::array();
  for (int i = 0; i < 33; ++i) arrays.push_back({0.01 * i, 2.0 - 0.02 * i, 0.1, 0.95});
  doc["frames"].push_back(arrays);
  write_text(dir / "mp.json", doc.dump());
  MediaPipeImportOptions o;
  o.fear_class = "cover_ears";
  o.subject = "me";
  const MotionClip c = import_mediapipe_pose(dir / "mp.json", o);
  ASSERT_EQ(c.frames.size(), 5u);
  EXPECT_EQ(c.fear_class, "cover_ears");
  // Landmark 15 (left wrist): x = 0.15, y = offset − 0.30.
  EXPECT_NEAR(c.frames[0].l_wrist.x(), 0.15, 1e-12);
  EXPECT_NEAR(c.frames[0].l_wrist.y(), -0.30, 1e-12);
  EXPECT_NEAR(c.frames[1].l_wrist.y(), 0.5 - 0.30, 1e-12);  // interpolated between frames 0 and 2
  EXPECT_NEAR(c.frames[3].l_wrist.y(), 1.5 - 0.30, 1e-12);  // interpolated between frames 2 and 4
  EXPECT_NEAR(c.frames[4].r_shoulder.x(), 0.12, 1e-12);     // landmark 12
  // Never-visible landmarks and wrong landmark counts are errors.
  nlohmann::json bad{{"fps", 30}, {"frames", {mediapipe_frame(0.0, 0.1)}}};
  write_text(dir / "bad.json", bad.dump());
  EXPECT_THROW(import_mediapipe_pose(dir / "bad.json", o), MotionDataError);
  write_text(dir / "bad2.json", R"({"fps":30,"frames":[[[0,0,0,1]]]})");
  EXPECT_THROW(import_mediapipe_pose(dir / "bad2.json", o), MotionDataError);
}

TEST(MotionClip, ResampleKeepsDurationAndInterpolates) {
  const MotionClip c = ramp_clip(31, 30);  // 1 s
  const MotionClip r = resample_clip(c, 15);
  ASSERT_EQ(r.frames.size(), 16u);
  EXPECT_DOUBLE_EQ(r.duration_s(), 1.0);
  EXPECT_NEAR(r.frames[5].l_elbow.y(), c.frames[10].l_elbow.y(), 1e-12);
  const MotionClip up = resample_clip(c, 60);
  ASSERT_EQ(up.frames.size(), 61u);
  EXPECT_NEAR(up.frames[1].l_elbow.y(), 0.5 * (c.frames[0].l_elbow.y() + c.frames[1].l_elbow.y()), 1e-12);
}

}  // namespace
}  // namespace startle::motion
