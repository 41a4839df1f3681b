// BVH reader and import: forward kinematics against positions computed by hand, channel order,
// the body frame and joint aliases of the conversion, a motion clip round trip, malformed files
// (error names file and line; the command writes nothing), and the real MPI EBMDB set.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "core/study/csv_table.hpp"
#include "models/motion/bvh.hpp"
#include "models/motion/bvh_import.hpp"
#include "models/motion/bvh_import_dir.hpp"
#include "models/motion/motion_clip.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace startle::motion {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

void expect_near(const Vector3d& got, const Vector3d& want, double tol, const std::string& what) {
  EXPECT_LT((got - want).norm(), tol) << what << ": got " << got.transpose() << ", want " << want.transpose();
}

// Base (translated root) → Upper → Lower → End Site. `root_channels` is the root's CHANNELS line
// and `frame1` the second frame's values; frame 0 is all zeros.
std::string chain_bvh(const std::string& root_channels, const std::string& frame1) {
  return "HIERARCHY\n"
         "ROOT Base\n"
         "{\n"
         "  OFFSET 0 0 0\n"
         "  CHANNELS 6 " + root_channels + "\n"
         "  JOINT Upper\n"
         "  {\n"
         "    OFFSET 0 2 0\n"
         "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
         "    JOINT Lower\n"
         "    {\n"
         "      OFFSET 1 0 0\n"
         "      CHANNELS 3 Yrotation Zrotation Xrotation\n"
         "      End Site\n"
         "      {\n"
         "        OFFSET 0 3 0\n"
         "      }\n"
         "    }\n"
         "  }\n"
         "}\n"
         "MOTION\n"
         "Frames: 2\n"
         "Frame Time: 0.5\n"
         "0 0 0 0 0 0 0 0 0 0 0 0\n" + frame1 + "\n";
}

const std::string kRootZX = "Xposition Yposition Zposition Zrotation Xrotation Yrotation";
// Root at (10,20,30) with Z=90°, X=90°; Upper Y=90°; Lower Z=30°.
const std::string kFrameZX = "10 20 30 90 90 0 0 0 90 0 30 0";

TEST(BvhReader, ParsesHierarchyAndChannels) {
  const BvhMotion m = parse_bvh(chain_bvh(kRootZX, kFrameZX), "chain.bvh");
  ASSERT_EQ(m.joints.size(), 4u);
  EXPECT_EQ(m.joints[0].name, "Base");
  EXPECT_EQ(m.joints[1].parent, 0);
  EXPECT_EQ(m.joints[2].parent, 1);
  EXPECT_TRUE(m.joints[3].end_site);
  EXPECT_EQ(m.channel_count, 12u);
  EXPECT_EQ(m.joints[2].first_channel, 9u);
  EXPECT_EQ(m.joints[2].channels[0], BvhChannel::y_rotation);
  EXPECT_EQ(m.frame_count(), 2u);
  EXPECT_EQ(m.frame_lines[1], 25u);
  EXPECT_DOUBLE_EQ(m.frame_time_s, 0.5);
  EXPECT_EQ(m.find_joint("Lower"), 2);
  EXPECT_EQ(m.find_joint("Missing"), -1);
}

// Column-vector rotations: Rz(90) (x,y,z)→(−y,x,z); Rx(90) (x,y,z)→(x,−z,y);
// Ry(90) (x,y,z)→(z,y,−x); Rz(30) (0,3,0)→(−1.5, 3·cos30 = 2.598, 0).
TEST(BvhReader, ForwardKinematicsMatchesHandComputation) {
  const BvhMotion m = parse_bvh(chain_bvh(kRootZX, kFrameZX), "chain.bvh");
  // Frame 0: no rotation, so positions are the summed offsets.
  const auto p0 = bvh_joint_positions(m, 0);
  expect_near(p0[0], {0, 0, 0}, 1e-12, "frame 0 Base");
  expect_near(p0[1], {0, 2, 0}, 1e-12, "frame 0 Upper");
  expect_near(p0[2], {1, 2, 0}, 1e-12, "frame 0 Lower");
  expect_near(p0[3], {1, 5, 0}, 1e-12, "frame 0 End");
  // Frame 1: R_base = Rz(90)·Rx(90).
  //   Upper = (10,20,30) + R_base·(0,2,0):  Rx → (0,0,2), Rz → (0,0,2)          = (10, 20, 32)
  //   Lower = Upper + R_base·Ry(90)·(1,0,0): Ry → (0,0,−1), Rx → (0,1,0), Rz → (−1,0,0) = (9, 20, 32)
  //   End   = Lower + R_base·Ry(90)·Rz(30)·(0,3,0): Rz30 → (−1.5,2.598,0), Ry → (0,2.598,1.5),
  //           Rx → (0,−1.5,2.598), Rz → (1.5,0,2.598)                          = (10.5, 20, 34.598)
  const double c30 = 3.0 * std::sqrt(3.0) / 2.0;
  const auto p1 = bvh_joint_positions(m, 1);
  expect_near(p1[0], {10, 20, 30}, 1e-9, "frame 1 Base");
  expect_near(p1[1], {10, 20, 32}, 1e-9, "frame 1 Upper");
  expect_near(p1[2], {9, 20, 32}, 1e-9, "frame 1 Lower");
  expect_near(p1[3], {10.5, 20, 32 + c30}, 1e-9, "frame 1 End");
  // The unit scale multiplies every position (cm → m).
  const auto p1m = bvh_joint_positions(m, 1, 0.01);
  expect_near(p1m[3], {0.105, 0.20, (32 + c30) / 100}, 1e-11, "frame 1 End in metres");
}

TEST(BvhReader, RotationChannelOrderMatters) {
  // The same values (X=90°, Z=90°) listed as Xrotation Zrotation: R_base = Rx(90)·Rz(90).
  //   Upper = (10,20,30) + R_base·(0,2,0):  Rz → (−2,0,0), Rx → (−2,0,0)          = (8, 20, 30)
  //   Lower = Upper + R_base·(0,0,−1):      Rz → (0,0,−1), Rx → (0,1,0)           = (8, 21, 30)
  //   End   = Lower + R_base·(0,2.598,1.5): Rz → (−2.598,0,1.5), Rx → (−2.598,−1.5,0)
  //                                                                       = (5.402, 19.5, 30)
  const BvhMotion m = parse_bvh(chain_bvh("Xposition Yposition Zposition Xrotation Zrotation Yrotation", kFrameZX), "xz.bvh");
  const double c30 = 3.0 * std::sqrt(3.0) / 2.0;
  const auto p = bvh_joint_positions(m, 1);
  expect_near(p[1], {8, 20, 30}, 1e-9, "Upper");
  expect_near(p[2], {8, 21, 30}, 1e-9, "Lower");
  expect_near(p[3], {8 - c30, 19.5, 30}, 1e-9, "End");
}

TEST(BvhReader, PositionAndRotationChannelsMayInterleave) {
  // The first frame's values reordered to the listed channels give the same pose as kRootZX.
  const BvhMotion m = parse_bvh(chain_bvh("Zrotation Yposition Xrotation Xposition Yrotation Zposition",
                                          "90 20 90 10 0 30 0 0 90 0 30 0"),
                                "mixed.bvh");
  const auto p = bvh_joint_positions(m, 1);
  expect_near(p[0], {10, 20, 30}, 1e-9, "Base");
  expect_near(p[3], {10.5, 20, 32 + 3.0 * std::sqrt(3.0) / 2.0}, 1e-9, "End");
}

// ---- malformed files: the message names the file and the line ----

std::string error_of(const std::string& text, const std::string& name = "bad.bvh", const BvhLimits& limits = {}) {
  const auto dir = test::scratch_dir("bvh-errors");
  write_text(dir / name, text);
  try {
    read_bvh(dir / name, limits);
  } catch (const MotionDataError& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_error(const std::string& text, const std::string& where, const std::string& why) {
  const std::string msg = error_of(text);
  EXPECT_NE(msg.find("bad.bvh:" + where + ":"), std::string::npos) << msg;
  EXPECT_NE(msg.find(why), std::string::npos) << msg;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(BvhErrors, UnknownChannelNamesFileAndLine) {
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "Zrotation Xrotation Yrotation\n    JOINT",
                       "Zrotation Wrotation Yrotation\n    JOINT"),
               "9", "unknown channel 'Wrotation'");
}

TEST(BvhErrors, WrongValueCountNamesFrameLine) {
  expect_error(chain_bvh(kRootZX, "10 20 30 90 90 0 0 0 90 0 30"), "25", "has 11 values, but the hierarchy has 12");
}

TEST(BvhErrors, NonFiniteAndNonNumbers) {
  expect_error(chain_bvh(kRootZX, "10 20 30 nan 90 0 0 0 90 0 30 0"), "25", "'nan' is not a finite number");
  expect_error(chain_bvh(kRootZX, "10 20 30 90 inf 0 0 0 90 0 30 0"), "25", "'inf' is not a finite number");
  expect_error(chain_bvh(kRootZX, "10 20 30 90 90 0 0 0 9O 0 30 0"), "25", "'9O' is not a number");
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "OFFSET 1 0 0", "OFFSET 1 x 0"), "12", "'x' is not a number");
}

TEST(BvhErrors, MissingBraces) {
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "JOINT Lower\n    {", "JOINT Lower\n"), "12", "missing '{' after JOINT 'Lower'");
  // Dropping the root's closing brace: MOTION arrives while Base is still open.
  std::string text = chain_bvh(kRootZX, kFrameZX);
  text = replace(text, "  }\n}\nMOTION", "  }\nMOTION");
  expect_error(text, "20", "missing '}' for joint 'Base' opened on line 2");
  // A file cut inside the hierarchy.
  const std::string full = chain_bvh(kRootZX, kFrameZX);
  expect_error(full.substr(0, full.find("    CHANNELS 3 Zrotation")), "9", "unexpected end of file, expected 'CHANNELS'");
}

TEST(BvhErrors, FrameCountMismatch) {
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "Frames: 2", "Frames: 3"), "22", "'Frames: 3' but 2 frame lines follow");
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "Frames: 2", "Frames: 1"), "25", "more frame lines than 'Frames: 1'");
}

TEST(BvhErrors, EmptyDuplicateAndOversized) {
  expect_error("", "1", "empty file");
  expect_error("  \n\n", "1", "empty file");
  expect_error("HELLO", "1", "expected 'HIERARCHY'");
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "JOINT Lower", "JOINT Upper"), "10", "duplicate joint name 'Upper'");
  BvhLimits small;
  small.max_bytes = 100;
  const std::string msg = error_of(chain_bvh(kRootZX, kFrameZX), "big.bvh", small);
  EXPECT_NE(msg.find("big.bvh:1: file is"), std::string::npos) << msg;
  EXPECT_NE(msg.find("more than the limit of 100"), std::string::npos) << msg;
  expect_error(replace(chain_bvh(kRootZX, kFrameZX), "Frame Time: 0.5", "Frame Time: 0"), "23", "outside (0, 10]");
}

// ---- conversion to motion clips ----

struct ArmNames {
  std::string prefix, hip, collar, upper, fore, hand;
};
const ArmNames kMpiNames{"", "Hip", "Collar", "Shoulder", "Elbow", "Wrist"};
const ArmNames kMixamoNames{"mixamorig:", "UpLeg", "Shoulder", "Arm", "ForeArm", "Hand"};

// Hips (root, 6 channels) with hips at ±10 cm, a chest 50 cm up, and per side a collar (3 cm
// out), upper arm (15 cm further out), elbow 30 cm and wrist 25 cm below: 11 joints × 3 channels
// after the root's 6 → 39 values a frame. The columns are: root 0–5, LeftHip 6–8, RightHip 9–11,
// Chest 12–14, LeftCollar 15–17, LeftUpper 18–20, LeftFore 21–23, LeftHand 24–26, RightCollar
// 27–29, RightUpper 30–32, RightFore 33–35, RightHand 36–38.
std::string arm_bvh(const ArmNames& n, const std::vector<std::string>& frames) {
  const std::string rot = "CHANNELS 3 Yrotation Xrotation Zrotation\n";
  auto side = [&](const std::string& s, double sign) {
    const std::string x = sign > 0 ? "" : "-";
    return "JOINT " + n.prefix + s + n.collar + "\n{\nOFFSET " + x + "3 0 0\n" + rot + "JOINT " + n.prefix + s + n.upper +
           "\n{\nOFFSET " + x + "15 0 0\n" + rot + "JOINT " + n.prefix + s + n.fore + "\n{\nOFFSET 0 -30 0\n" + rot +
           "JOINT " + n.prefix + s + n.hand + "\n{\nOFFSET 0 -25 0\n" + rot +
           "End Site\n{\nOFFSET 0 -18 0\n}\n}\n}\n}\n}\n";
  };
  auto hip = [&](const std::string& s, const std::string& x) {
    return "JOINT " + n.prefix + s + n.hip + "\n{\nOFFSET " + x + " 0 0\n" + rot + "End Site\n{\nOFFSET 0 -40 0\n}\n}\n";
  };
  std::string t = "HIERARCHY\nROOT " + n.prefix + "Hips\n{\nOFFSET 0 0 0\n"
                  "CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n" +
                  hip("Left", "10") + hip("Right", "-10") + "JOINT " + n.prefix + "Chest\n{\nOFFSET 0 50 0\n" + rot +
                  side("Left", 1) + side("Right", -1) + "}\n}\nMOTION\nFrames: " + std::to_string(frames.size()) +
                  "\nFrame Time: 0.04\n";
  for (const auto& f : frames) t += f + "\n";
  return t;
}

// 39 values: the root's six, then the given joint's Yrotation Xrotation Zrotation at column `col`.
std::string frame(const std::vector<double>& root, std::map<int, std::array<double, 3>> rotations = {}) {
  std::vector<double> v(39, 0.0);
  for (std::size_t i = 0; i < root.size(); ++i) v[i] = root[i];
  for (const auto& [col, yxz] : rotations)
    for (int k = 0; k < 3; ++k) v[static_cast<std::size_t>(col + k)] = yxz[static_cast<std::size_t>(k)];
  std::string s;
  for (double d : v) s += (s.empty() ? "" : " ") + std::to_string(d);
  return s;
}

TEST(BvhImport, BodyFrameFollowsMediaPipeConvention) {
  // Frame 0: T-pose, arms straight down below the shoulders. Frame 1: the left upper arm
  // rotated Xrotation −90°: Rx(−90) (x,y,z) → (x, z, −y), so the arm (0,−30,0) points to +z, the
  // subject's front (their toes would point there) — towards the camera, MediaPipe z < 0.
  const std::string text = arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0}), frame({0, 0, 0, 0, 0, 0}, {{18, {0, -90, 0}}})});
  const MotionClip clip = bvh_to_motion_clip(parse_bvh(text, "arms.bvh"), BvhImportOptions{});
  ASSERT_EQ(clip.frames.size(), 2u);
  EXPECT_NEAR(clip.fps, 25.0, 1e-12);
  const auto& f0 = clip.frames[0];
  // Origin between the hips; x = subject's left, y = down: shoulders 50 cm up are y = −0.5.
  expect_near(f0.l_shoulder, {0.18, -0.50, 0}, 1e-12, "l_shoulder");
  expect_near(f0.l_elbow, {0.18, -0.20, 0}, 1e-12, "l_elbow");
  expect_near(f0.l_wrist, {0.18, 0.05, 0}, 1e-12, "l_wrist");
  expect_near(f0.r_shoulder, {-0.18, -0.50, 0}, 1e-12, "r_shoulder");
  expect_near(f0.r_wrist, {-0.18, 0.05, 0}, 1e-12, "r_wrist");
  const auto& f1 = clip.frames[1];
  expect_near(f1.l_elbow, {0.18, -0.50, -0.30}, 1e-12, "l_elbow forward");
  expect_near(f1.l_wrist, {0.18, -0.50, -0.55}, 1e-12, "l_wrist forward");
  expect_near(f1.r_wrist, {-0.18, 0.05, 0}, 1e-12, "r_wrist unchanged");
}

TEST(BvhImport, FacingAndPlaceDoNotMatter) {
  // The same pose with the whole body turned 90° (root Yrotation) and moved by (100, 5, 50) cm,
  // and once more turned −135°: identical landmarks, since the body frame turns and moves along.
  const std::map<int, std::array<double, 3>> pose{{18, {20, -60, 10}}, {21, {0, -45, 0}}, {30, {-10, 30, 5}}, {12, {0, -15, 0}}};
  const std::string text = arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0}, pose), frame({100, 5, 50, 90, 0, 0}, pose),
                                               frame({-30, 0, 7, -135, 0, 0}, pose)});
  const MotionClip clip = bvh_to_motion_clip(parse_bvh(text, "turned.bvh"), BvhImportOptions{});
  for (std::size_t i = 1; i < 3; ++i) {
    const auto& a = clip.frames[0];
    const auto& b = clip.frames[i];
    expect_near(b.l_elbow, a.l_elbow, 1e-12, "l_elbow");
    expect_near(b.l_wrist, a.l_wrist, 1e-12, "l_wrist");
    expect_near(b.r_elbow, a.r_elbow, 1e-12, "r_elbow");
    expect_near(b.r_wrist, a.r_wrist, 1e-12, "r_wrist");
    expect_near(b.l_shoulder, a.l_shoulder, 1e-12, "l_shoulder");
  }
}

TEST(BvhImport, DropsFirstFrameAndResamples) {
  const std::string text = arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0}), frame({0, 0, 0, 0, 0, 0}, {{18, {0, -90, 0}}}),
                                               frame({0, 0, 0, 0, 0, 0}, {{18, {0, -90, 0}}})});
  BvhImportOptions o;
  o.drop_first_frame = true;
  const MotionClip dropped = bvh_to_motion_clip(parse_bvh(text, "t.bvh"), o);
  ASSERT_EQ(dropped.frames.size(), 2u);
  expect_near(dropped.frames[0].l_wrist, {0.18, -0.50, -0.55}, 1e-12, "first kept frame");
  o.drop_first_frame = false;
  o.fps = 50;  // 25 fps → 50 fps: 3 frames over 0.08 s become 5
  const MotionClip resampled = bvh_to_motion_clip(parse_bvh(text, "t.bvh"), o);
  EXPECT_EQ(resampled.frames.size(), 5u);
  EXPECT_DOUBLE_EQ(resampled.fps, 50);
}

TEST(BvhImport, MixamoNamesResolveThroughAliases) {
  // Mixamo's LeftShoulder is the clavicle; the shoulder landmark must be LeftArm, 18 cm out.
  const std::string text = arm_bvh(kMixamoNames, {frame({0, 0, 0, 0, 0, 0})});
  const BvhMotion m = parse_bvh(text, "mixamo.bvh");
  const BvhArmJoints j = resolve_bvh_arm_joints(m);
  EXPECT_EQ(m.joints[static_cast<std::size_t>(j.l_shoulder)].name, "mixamorig:LeftArm");
  EXPECT_EQ(m.joints[static_cast<std::size_t>(j.r_wrist)].name, "mixamorig:RightHand");
  EXPECT_EQ(m.joints[static_cast<std::size_t>(j.l_hip)].name, "mixamorig:LeftUpLeg");
  const MotionClip clip = bvh_to_motion_clip(m, BvhImportOptions{});
  expect_near(clip.frames[0].l_shoulder, {0.18, -0.50, 0}, 1e-12, "l_shoulder");
  expect_near(clip.frames[0].r_elbow, {-0.18, -0.20, 0}, 1e-12, "r_elbow");
}

TEST(BvhImport, UserJointNamesOverrideAliases) {
  const BvhMotion m = parse_bvh(arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0})}), "mpi.bvh");
  BvhImportOptions o;
  set_bvh_joint_name(o.joints, "l_shoulder", "LeftCollar");
  const MotionClip clip = bvh_to_motion_clip(m, o);
  expect_near(clip.frames[0].l_shoulder, {0.03, -0.50, 0}, 1e-12, "l_shoulder = collar");
  EXPECT_THROW(set_bvh_joint_name(o.joints, "l_knee", "X"), std::invalid_argument);
  // An elbow that is not below the named shoulder is refused, naming both.
  BvhJointNames wrong;
  set_bvh_joint_name(wrong, "l_shoulder", "RightShoulder");
  try {
    resolve_bvh_arm_joints(m, wrong);
    ADD_FAILURE() << "no error";
  } catch (const MotionDataError& e) {
    EXPECT_NE(std::string(e.what()).find("'LeftElbow' is not below 'RightShoulder'"), std::string::npos) << e.what();
  }
  BvhJointNames absent;
  set_bvh_joint_name(absent, "r_wrist", "NoSuchJoint");
  EXPECT_THROW(resolve_bvh_arm_joints(m, absent), MotionDataError);
}

TEST(BvhImport, MissingArmJointNamesTheSlot) {
  const BvhMotion m = parse_bvh(chain_bvh(kRootZX, kFrameZX), "chain.bvh");
  try {
    resolve_bvh_arm_joints(m);
    ADD_FAILURE() << "no error";
  } catch (const MotionDataError& e) {
    EXPECT_NE(std::string(e.what()).find("chain.bvh: no joint for l_shoulder (tried LeftUpperArm"), std::string::npos) << e.what();
  }
}

TEST(BvhImport, RoundTripThroughMotionClipFile) {
  const std::map<int, std::array<double, 3>> pose{{18, {20, -60, 10}}, {21, {0, -45, 0}}, {33, {-10, 30, 5}}};
  const std::string text = arm_bvh(kMpiNames, {frame({1, 2, 3, 10, 0, 0}), frame({1, 2, 3, 12, 0, 0}, pose),
                                               frame({2, 2, 3, 14, 0, 0}, pose)});
  const auto dir = test::scratch_dir("bvh-roundtrip");
  write_text(dir / "take_07.bvh", text);
  BvhImportOptions o;
  o.fear_class = "cover_head";
  o.subject = "actor1";
  const MotionClip clip = import_bvh(dir / "take_07.bvh", o);
  EXPECT_EQ(clip.id, "take_07");
  EXPECT_EQ(clip.source, "bvh:take_07.bvh");
  write_motion_clip(dir / "take_07.json", clip);
  const MotionClip back = read_motion_clip(dir / "take_07.json");
  EXPECT_EQ(back.id, clip.id);
  EXPECT_EQ(back.fear_class, "cover_head");
  EXPECT_EQ(back.subject, "actor1");
  EXPECT_EQ(back.source, clip.source);
  EXPECT_DOUBLE_EQ(back.fps, clip.fps);
  ASSERT_EQ(back.frames.size(), clip.frames.size());
  for (std::size_t i = 0; i < clip.frames.size(); ++i) {
    const auto& a = clip.frames[i];
    const auto& b = back.frames[i];
    const std::array<std::pair<Vector3d, Vector3d>, 6> points{{{a.l_shoulder, b.l_shoulder}, {a.l_elbow, b.l_elbow},
                                                               {a.l_wrist, b.l_wrist}, {a.r_shoulder, b.r_shoulder},
                                                               {a.r_elbow, b.r_elbow}, {a.r_wrist, b.r_wrist}}};
    for (const auto& [x, y] : points)
      EXPECT_LE((x - y).cwiseAbs().maxCoeff(), 0.5e-4 + 1e-12) << "frame " << i;  // the file keeps 0.1 mm
  }
}

// ---- the command through the real binary ----

TEST(ImportMotionCommand, BadFileFailsNamingFileAndLineAndWritesNothing) {
  const auto dir = test::scratch_dir("import-bad");
  fs::create_directories(dir / "bvh" / "sub");
  write_text(dir / "bvh" / "good.bvh", arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0})}));
  write_text(dir / "bvh" / "sub" / "zz_bad.bvh", chain_bvh(kRootZX, "10 20 30 nan 90 0 0 0 90 0 30 0"));
  auto r = test::run_startle({"import", "motion", "--bvh", (dir / "bvh").string(), "--out", (dir / "out").string(), "--json"});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("zz_bad.bvh:25:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'nan' is not a finite number"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  // An existing output folder is left exactly as it was.
  fs::create_directories(dir / "out");
  write_text(dir / "out" / "keep.txt", "x");
  r = test::run_startle({"import", "motion", "--bvh", (dir / "bvh").string(), "--out", (dir / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir / "out")) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"keep.txt"});
}

TEST(ImportMotionCommand, ConvertsLabelsAndSkipsUnlisted) {
  const auto dir = test::scratch_dir("import-good");
  fs::create_directories(dir / "bvh" / "Fear");
  write_text(dir / "bvh" / "Fear" / "a1_fear.bvh", arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0}), frame({0, 0, 0, 0, 0, 0}),
                                                                      frame({0, 0, 0, 0, 0, 0}, {{18, {0, -90, 0}}})}));
  write_text(dir / "bvh" / "unlisted.BVH", arm_bvh(kMpiNames, {frame({0, 0, 0, 0, 0, 0}), frame({0, 0, 0, 0, 0, 0})}));
  write_text(dir / "meta.csv", "file,label,actor\nFear/a1_fear.bvh,Fear,A1\n");
  auto r = test::run_startle({"import", "motion", "--bvh", (dir / "bvh").string(), "--out", (dir / "out").string(),
                              "--label-from-metadata", (dir / "meta.csv").string(), "--drop-first-frame", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  EXPECT_EQ(j.at("clips"), 1);
  EXPECT_EQ(j.at("frames"), 2);
  EXPECT_EQ(j.at("out"), fs::absolute(dir / "out").string());
  ASSERT_EQ(j.at("skipped").size(), 1u);
  EXPECT_EQ(j["skipped"][0].at("file"), "unlisted.BVH");
  const MotionClip c = read_motion_clip(dir / "out" / "a1_fear.json");
  EXPECT_EQ(c.fear_class, "Fear");
  EXPECT_EQ(c.subject, "A1");
  EXPECT_EQ(c.source, "bvh:Fear/a1_fear.bvh label=Fear");
  EXPECT_NEAR(c.frames[1].l_wrist.z(), -0.55, 1e-9);
  // --fear-class wins over the label; without metadata nothing is skipped.
  r = test::run_startle({"import", "motion", "--bvh", (dir / "bvh").string(), "--out", (dir / "out2").string(),
                         "--fear-class", "cover_head", "--joint", "l_shoulder=LeftCollar", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.last_json().at("clips"), 2);
  EXPECT_EQ(read_motion_clip(dir / "out2" / "unlisted.json").fear_class, "cover_head");
  EXPECT_NEAR(read_motion_clip(dir / "out2" / "unlisted.json").frames[0].l_shoulder.x(), 0.03, 1e-9);
  r = test::run_startle({"import", "motion", "--bvh", (dir / "bvh").string(), "--out", (dir / "out3").string(),
                         "--joint", "l_knee=X"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

// ---- the real data set ----

TEST(ImportMotionCommand, RealMpiDatasetHasPlausibleAnatomy) {
  const fs::path data = test::data_dir() / "motion" / "mpi_ebmdb";
  STARTLE_REQUIRE_PATH(data / "metadata.csv");
  const study::CsvTable meta = study::read_csv(data / "metadata.csv");
  std::size_t expected_frames = 0;
  std::map<std::string, std::size_t> expected_classes;
  std::map<std::string, std::string> actor_of;
  for (const auto& row : meta.rows) {
    expected_frames += std::stoul(row[*meta.column("n_frames")]) - 1;  // frame 0 (T-pose) dropped
    ++expected_classes[row[*meta.column("label")]];
    actor_of[fs::path(row[*meta.column("file")]).stem().string()] = row[*meta.column("actor")];
  }
  const auto out = test::scratch_dir("import-mpi");
  const auto r = test::run_startle({"import", "motion", "--bvh", data.string(), "--out", (out / "clips").string(),
                                    "--label-from-metadata", (data / "metadata.csv").string(), "--drop-first-frame", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  EXPECT_EQ(j.at("clips"), 224);
  EXPECT_EQ(j.at("frames"), expected_frames);
  EXPECT_TRUE(j.at("skipped").empty());
  std::cout << "[ import ] 224 clips, " << expected_frames << " frames in " << j.at("seconds") << " s (this build)\n";

  const auto clips = read_motion_dir(out / "clips");
  ASSERT_EQ(clips.size(), 224u);
  std::map<std::string, std::size_t> classes;
  for (const auto& c : clips) {
    ++classes[c.fear_class];
    EXPECT_EQ(c.subject, actor_of.at(c.id)) << c.id;
    EXPECT_NEAR(c.fps, 30.0, 0.01) << c.id;
    for (int side = 0; side < 2; ++side) {
      double lo = 1e9, hi = 0, fore_lo = 1e9, fore_hi = 0;
      for (const auto& f : c.frames) {
        const double upper = side == 0 ? (f.l_elbow - f.l_shoulder).norm() : (f.r_elbow - f.r_shoulder).norm();
        const double fore = side == 0 ? (f.l_wrist - f.l_elbow).norm() : (f.r_wrist - f.r_elbow).norm();
        lo = std::min(lo, upper);
        hi = std::max(hi, upper);
        fore_lo = std::min(fore_lo, fore);
        fore_hi = std::max(fore_hi, fore);
        // The subject's left shoulder is on the image's right (+x) and above the hips (y < 0).
        ASSERT_GT(f.l_shoulder.x(), f.r_shoulder.x()) << c.id;
        ASSERT_LT(f.l_shoulder.y(), -0.2) << c.id;
        ASSERT_LT(f.r_shoulder.y(), -0.2) << c.id;
      }
      // Rigid segments: the upper arm keeps its length (the file rounds each coordinate to 0.1 mm).
      EXPECT_GE(lo, 0.2) << c.id;
      EXPECT_LE(hi, 0.4) << c.id;
      EXPECT_LT(hi - lo, 0.003) << c.id << " side " << side;
      EXPECT_GE(fore_lo, 0.15) << c.id;
      EXPECT_LE(fore_hi, 0.35) << c.id;
      EXPECT_LT(fore_hi - fore_lo, 0.003) << c.id << " side " << side;
    }
  }
  EXPECT_EQ(classes, expected_classes);
}

}  // namespace
}  // namespace startle::motion
