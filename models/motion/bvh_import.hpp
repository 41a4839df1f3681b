// Turns BVH motion capture into motion clips: the BVH joints that play MediaPipe's shoulder,
// elbow and wrist landmarks (found by a small alias table of common exporters' names, or named
// by the user), expressed in a body frame in MediaPipe's world-landmark convention (metres).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "models/motion/bvh.hpp"
#include "models/motion/motion_clip.hpp"

namespace startle::motion {

// BVH joint names for each landmark; an empty name is looked up in the alias table
// (bvh_joint_aliases). The hips only orient and centre the body frame.
struct BvhJointNames {
  std::string l_shoulder, l_elbow, l_wrist, r_shoulder, r_elbow, r_wrist, l_hip, r_hip;
};

// The landmark slots by name ("l_shoulder", …, "r_hip"), for a user's "slot=JointName" override.
// Throws std::invalid_argument for an unknown slot.
void set_bvh_joint_name(BvhJointNames& names, const std::string& slot, const std::string& joint);
std::vector<std::string> bvh_joint_slots();

// Candidate names for a slot, most specific first, e.g. l_shoulder: LeftUpperArm (Xsens MVN),
// LeftArm (Mixamo, Rokoko, Vicon, CMU), LUArm (OptiTrack Motive), LeftShoulder (MPI EBMDB, whose
// LeftShoulder is the upper arm below a LeftCollar). Matching ignores case and a "namespace:"
// prefix (mixamorig:LeftArm).
const std::vector<std::string>& bvh_joint_aliases(const std::string& slot);

// Indices into BvhMotion::joints; hips are −1 when the skeleton has none (the body frame then
// centres on the root and orients by the shoulder line).
struct BvhArmJoints {
  int l_shoulder = -1, l_elbow = -1, l_wrist = -1, r_shoulder = -1, r_elbow = -1, r_wrist = -1;
  int l_hip = -1, r_hip = -1;
};

// Resolves every slot and checks each arm is one chain (shoulder above elbow above wrist);
// MotionDataError naming the file, the slot and the names tried otherwise.
BvhArmJoints resolve_bvh_arm_joints(const BvhMotion& motion, const BvhJointNames& names = {});

enum class BvhUpAxis { y, z };

struct BvhImportOptions {
  double unit_scale = 0.01;        // file units → metres (cm for most exporters)
  bool drop_first_frame = false;   // many exporters (MPI EBMDB among them) put a T-pose there
  double fps = 0.0;                // > 0: resample to this rate; 0 keeps 1 / Frame Time
  BvhUpAxis up = BvhUpAxis::y;
  BvhJointNames joints;
  std::string fear_class;
  std::string subject = "unknown";
};

// Per frame, the body frame is centred between the hips, "left" is the right→left hip line made
// horizontal and "up" the world's up axis, so where the subject sits and which way they face do
// not matter while leaning and shrugging stay in the data. Landmarks then follow MediaPipe's
// world convention for a subject facing the camera: x = the subject's left, y = down,
// z = the subject's back (away from the camera).
MotionClip bvh_to_motion_clip(const BvhMotion& motion, const BvhImportOptions& options);

// read_bvh + bvh_to_motion_clip; id = the file stem, source = "bvh:<file name>".
MotionClip import_bvh(const std::filesystem::path& file, const BvhImportOptions& options);

}  // namespace startle::motion
