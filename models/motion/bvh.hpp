// A reader for BVH motion capture (the text format Xsens, Vicon, OptiTrack, Rokoko and Mixamo
// export) and its forward kinematics: the world position of every joint in every frame.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "models/motion/motion_clip.hpp"

namespace startle::motion {

// A malformed BVH file; the message starts with "<file>:<line>: " so a user can go there.
class BvhError : public MotionDataError {
 public:
  BvhError(const std::string& origin, std::size_t line, const std::string& reason)
      : MotionDataError(origin + ":" + std::to_string(line), reason) {}
};

enum class BvhChannel { x_position, y_position, z_position, x_rotation, y_rotation, z_rotation };

struct BvhJoint {
  std::string name;               // End Sites are named "<parent>/End Site"
  int parent = -1;                // index into BvhMotion::joints; −1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent joint, file units
  std::vector<BvhChannel> channels;  // in the order the CHANNELS line lists them
  std::size_t first_channel = 0;     // column of channels[0] in a frame's values
  bool end_site = false;
  std::size_t line = 0;              // where the joint is declared, for messages
};

struct BvhMotion {
  std::string origin;              // the file it came from, for messages
  std::vector<BvhJoint> joints;    // every parent comes before its children
  std::size_t channel_count = 0;   // values per frame
  double frame_time_s = 0.0;
  std::vector<double> values;      // frame-major: frame f's channels at [f·channel_count, …)
  std::vector<std::size_t> frame_lines;  // source line of each frame

  std::size_t frame_count() const { return frame_lines.size(); }
  // Index of the joint (not End Site) with exactly this name, or −1.
  int find_joint(const std::string& name) const;
};

struct BvhLimits {
  std::size_t max_bytes = std::size_t{256} << 20;  // a 256 MB BVH is hours of a full body at 120 fps
  std::size_t max_joints = 4096;
};

BvhMotion parse_bvh(const std::string& text, const std::string& origin, const BvhLimits& limits = {});
BvhMotion read_bvh(const std::filesystem::path& file, const BvhLimits& limits = {});

// Local rotation of a joint's channel values (degrees), composed in the listed order:
// CHANNELS … Zrotation Xrotation Yrotation gives R = Rz·Rx·Ry (a child's vector v is R·v in the
// parent's axes). Position channels are ignored here.
Eigen::Matrix3d bvh_local_rotation(const std::vector<BvhChannel>& channels, const double* values);

// World position of every joint (End Sites included, same indices as `joints`) in `frame`, in
// file units × unit_scale. A joint sits at parent + R_parent·(offset + its position channels).
std::vector<Eigen::Vector3d> bvh_joint_positions(const BvhMotion& motion, std::size_t frame, double unit_scale = 1.0);

}  // namespace startle::motion
