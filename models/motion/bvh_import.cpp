#include "models/motion/bvh_import.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <map>
#include <stdexcept>

namespace startle::motion {
namespace {

using Eigen::Vector3d;

struct Slot {
  const char* name;
  std::string BvhJointNames::*field;
  int BvhArmJoints::*index;
  bool required;
};

constexpr std::array<Slot, 8> kSlots{{
    {"l_shoulder", &BvhJointNames::l_shoulder, &BvhArmJoints::l_shoulder, true},
    {"l_elbow", &BvhJointNames::l_elbow, &BvhArmJoints::l_elbow, true},
    {"l_wrist", &BvhJointNames::l_wrist, &BvhArmJoints::l_wrist, true},
    {"r_shoulder", &BvhJointNames::r_shoulder, &BvhArmJoints::r_shoulder, true},
    {"r_elbow", &BvhJointNames::r_elbow, &BvhArmJoints::r_elbow, true},
    {"r_wrist", &BvhJointNames::r_wrist, &BvhArmJoints::r_wrist, true},
    {"l_hip", &BvhJointNames::l_hip, &BvhArmJoints::l_hip, false},
    {"r_hip", &BvhJointNames::r_hip, &BvhArmJoints::r_hip, false},
}};

const Slot& find_slot(const std::string& name) {
  for (const auto& s : kSlots)
    if (name == s.name) return s;
  std::string known;
  for (const auto& s : kSlots) known += (known.empty() ? "" : ", ") + std::string(s.name);
  throw std::invalid_argument("unknown joint slot '" + name + "' (expected one of " + known + ")");
}

// Exporters disagree on case (LeftForearm/LeftForeArm) and some prefix a namespace
// (mixamorig:LeftArm), neither of which changes which bone it is.
std::string normalised(const std::string& name) {
  const auto colon = name.rfind(':');
  std::string s = colon == std::string::npos ? name : name.substr(colon + 1);
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The joint with this exact name, else the only one whose normalised name matches; −1 if none.
int match_joint(const BvhMotion& m, const std::string& wanted) {
  if (const int exact = m.find_joint(wanted); exact >= 0) return exact;
  const std::string key = normalised(wanted);
  int found = -1;
  for (std::size_t i = 0; i < m.joints.size(); ++i) {
    if (m.joints[i].end_site || normalised(m.joints[i].name) != key) continue;
    if (found >= 0)
      throw MotionDataError(m.origin, "joints '" + m.joints[static_cast<std::size_t>(found)].name + "' and '" +
                                          m.joints[i].name + "' both match '" + wanted + "'");
    found = static_cast<int>(i);
  }
  return found;
}

bool is_ancestor(const BvhMotion& m, int ancestor, int joint) {
  for (int j = m.joints[static_cast<std::size_t>(joint)].parent; j >= 0; j = m.joints[static_cast<std::size_t>(j)].parent)
    if (j == ancestor) return true;
  return false;
}

Vector3d horizontal(const Vector3d& v, const Vector3d& up) { return v - v.dot(up) * up; }

}  // namespace

void set_bvh_joint_name(BvhJointNames& names, const std::string& slot, const std::string& joint) {
  names.*(find_slot(slot).field) = joint;
}

std::vector<std::string> bvh_joint_slots() {
  std::vector<std::string> out;
  for (const auto& s : kSlots) out.emplace_back(s.name);
  return out;
}

const std::vector<std::string>& bvh_joint_aliases(const std::string& slot) {
  // Where one exporter's name means another bone in a second exporter's skeleton (Mixamo's
  // LeftShoulder is the clavicle, MPI's the upper arm), the more specific name comes first: a
  // skeleton with both LeftArm and LeftShoulder is the Mixamo kind. Likewise LeftWrist before
  // LeftHand, for skeletons that have a hand joint below the wrist.
  static const std::map<std::string, std::vector<std::string>> aliases = {
      {"l_shoulder", {"LeftUpperArm", "LeftArm", "LUArm", "LeftShoulder"}},
      {"l_elbow", {"LeftElbow", "LeftForeArm", "LeftLowerArm", "LFArm"}},
      {"l_wrist", {"LeftWrist", "LeftHand", "LHand"}},
      {"r_shoulder", {"RightUpperArm", "RightArm", "RUArm", "RightShoulder"}},
      {"r_elbow", {"RightElbow", "RightForeArm", "RightLowerArm", "RFArm"}},
      {"r_wrist", {"RightWrist", "RightHand", "RHand"}},
      {"l_hip", {"LeftUpLeg", "LeftUpperLeg", "LeftThigh", "LThigh", "LeftHip"}},
      {"r_hip", {"RightUpLeg", "RightUpperLeg", "RightThigh", "RThigh", "RightHip"}},
  };
  const auto it = aliases.find(find_slot(slot).name);
  return it->second;
}

BvhArmJoints resolve_bvh_arm_joints(const BvhMotion& m, const BvhJointNames& names) {
  BvhArmJoints out;
  for (const auto& slot : kSlots) {
    const std::string& given = names.*(slot.field);
    int index = -1;
    if (!given.empty()) {
      index = match_joint(m, given);
      if (index < 0) throw MotionDataError(m.origin, std::string(slot.name) + ": no joint named '" + given + "'");
    } else {
      std::string tried;
      for (const auto& alias : bvh_joint_aliases(slot.name)) {
        index = match_joint(m, alias);
        if (index >= 0) break;
        tried += (tried.empty() ? "" : ", ") + alias;
      }
      if (index < 0 && slot.required)
        throw MotionDataError(m.origin, std::string("no joint for ") + slot.name + " (tried " + tried +
                                            "); name it explicitly, e.g. --joint " + slot.name + "=JointName");
    }
    out.*(slot.index) = index;
  }
  auto chain = [&](int upper, int lower, const char* what) {
    if (!is_ancestor(m, upper, lower))
      throw MotionDataError(m.origin, std::string(what) + ": '" + m.joints[static_cast<std::size_t>(lower)].name +
                                          "' is not below '" + m.joints[static_cast<std::size_t>(upper)].name +
                                          "' in the hierarchy");
  };
  chain(out.l_shoulder, out.l_elbow, "left arm");
  chain(out.l_elbow, out.l_wrist, "left arm");
  chain(out.r_shoulder, out.r_elbow, "right arm");
  chain(out.r_elbow, out.r_wrist, "right arm");
  if ((out.l_hip < 0) != (out.r_hip < 0))
    throw MotionDataError(m.origin, "only one hip joint found; name both (l_hip, r_hip) or neither");
  return out;
}

MotionClip bvh_to_motion_clip(const BvhMotion& m, const BvhImportOptions& o) {
  if (!(o.unit_scale > 0) || !std::isfinite(o.unit_scale)) throw std::invalid_argument("BVH import: unit scale must be > 0");
  const double file_fps = 1.0 / m.frame_time_s;
  if (file_fps > 1000) throw MotionDataError(m.origin, "frame rate " + std::to_string(file_fps) + " fps is above 1000");
  const BvhArmJoints j = resolve_bvh_arm_joints(m, o.joints);
  const std::size_t first = o.drop_first_frame ? 1 : 0;
  if (m.frame_count() <= first) throw MotionDataError(m.origin, "no frames left after dropping frame 0");
  const Vector3d up = o.up == BvhUpAxis::y ? Vector3d::UnitY() : Vector3d::UnitZ();
  const bool hips = j.l_hip >= 0;

  MotionClip clip;
  clip.fps = file_fps;
  clip.fear_class = o.fear_class;
  clip.subject = o.subject;
  clip.source = "bvh:" + std::filesystem::path(m.origin).filename().string();
  clip.frames.reserve(m.frame_count() - first);
  for (std::size_t f = first; f < m.frame_count(); ++f) {
    const auto p = bvh_joint_positions(m, f, o.unit_scale);
    auto at = [&](int index) { return p[static_cast<std::size_t>(index)]; };
    const Vector3d origin = hips ? 0.5 * (at(j.l_hip) + at(j.r_hip)) : at(0);
    const Vector3d across = hips ? at(j.l_hip) - at(j.r_hip) : at(j.l_shoulder) - at(j.r_shoulder);
    const Vector3d left_h = horizontal(across, up);
    if (left_h.norm() < 1e-6)
      throw MotionDataError(m.origin + ":" + std::to_string(m.frame_lines[f]),
                            std::string("the ") + (hips ? "hip" : "shoulder") + " line is vertical (wrong --up axis?)");
    const Vector3d left = left_h.normalized();
    const Vector3d forward = left.cross(up);  // x forward, y left, z up is right-handed
    auto mp = [&](int index) {
      const Vector3d d = at(index) - origin;
      return Vector3d(d.dot(left), -d.dot(up), -d.dot(forward));
    };
    kinematics::HumanArmFrame frame;
    frame.l_shoulder = mp(j.l_shoulder);
    frame.l_elbow = mp(j.l_elbow);
    frame.l_wrist = mp(j.l_wrist);
    frame.r_shoulder = mp(j.r_shoulder);
    frame.r_elbow = mp(j.r_elbow);
    frame.r_wrist = mp(j.r_wrist);
    clip.frames.push_back(frame);
  }
  if (o.fps > 0) clip = resample_clip(clip, o.fps);
  return clip;
}

MotionClip import_bvh(const std::filesystem::path& file, const BvhImportOptions& options) {
  MotionClip clip = bvh_to_motion_clip(read_bvh(file), options);
  clip.id = file.stem().string();
  return clip;
}

}  // namespace startle::motion
