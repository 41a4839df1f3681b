#include "core/video/arm_view.hpp"

#include <opencv2/imgproc.hpp>

#include "core/kinematics/arm_fk.hpp"

namespace startle::video {
namespace kin = startle::kinematics;

namespace {

// One orthographic view: `horizontal` picks the torso axis drawn to the right (y: front view,
// x: side view), z is up.
void draw_projection(cv::Mat& img, cv::Rect area, const std::array<kin::ArmPoints, 2>& arms, double neck_z,
                     bool front, const std::string& title) {
  const double scale = std::min(area.width, area.height) / 0.62;  // metres → pixels
  const cv::Point2d centre(area.x + area.width / 2.0, area.y + area.height * 0.45);
  auto project = [&](const Eigen::Vector3d& p) {
    const double h = front ? p.y() : p.x();
    return cv::Point(static_cast<int>(std::lround(centre.x + h * scale)), static_cast<int>(std::lround(centre.y - p.z() * scale)));
  };
  cv::rectangle(img, area, cv::Scalar(40, 40, 40), cv::FILLED);
  // Torso and head outline (fixed, for orientation).
  const double half_w = front ? 0.055 : 0.04;
  const Eigen::Vector3d top_l(front ? half_w : -half_w, front ? half_w : 0, 0.10), bottom_r(front ? -half_w : half_w, front ? -half_w : 0, -0.12);
  cv::rectangle(img, project(top_l), project(bottom_r), cv::Scalar(110, 110, 110), cv::FILLED);
  cv::circle(img, project(Eigen::Vector3d(0, 0, neck_z + 0.06)), static_cast<int>(0.05 * scale), cv::Scalar(150, 150, 150), cv::FILLED);
  const cv::Scalar colours[2] = {cv::Scalar(255, 180, 60), cv::Scalar(60, 160, 255)};  // left blue, right orange
  for (int s = 0; s < 2; ++s) {
    const auto& a = arms[static_cast<std::size_t>(s)];
    const cv::Point pts[4] = {project(a.shoulder), project(a.elbow), project(a.wrist), project(a.hand)};
    for (int i = 0; i < 3; ++i) cv::line(img, pts[i], pts[i + 1], colours[s], 4, cv::LINE_AA);
    for (const auto& p : pts) cv::circle(img, p, 4, cv::Scalar(240, 240, 240), cv::FILLED, cv::LINE_AA);
  }
  cv::putText(img, title, cv::Point(area.x + 6, area.y + 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(220, 220, 220), 1,
              cv::LINE_AA);
}

}  // namespace

kin::ArmAngles arm_angles_from(kin::ArmSide side, const std::map<std::string, double>& angles, const kin::ArmAngles& missing) {
  kin::ArmAngles q = missing;
  const auto& names = kin::NaoModel::arm_joint_names(side);
  for (int i = 0; i < kin::kArmJointCount; ++i)
    if (auto it = angles.find(names[static_cast<std::size_t>(i)]); it != angles.end()) q[static_cast<std::size_t>(i)] = it->second;
  return q;
}

void draw_arm_view(cv::Mat& panel, const kin::NaoModel& model, const std::map<std::string, double>& angles) {
  std::array<kin::ArmPoints, 2> arms;
  for (auto side : kin::kArmSides)
    arms[static_cast<std::size_t>(side)] = kin::forward_kinematics(model, side, arm_angles_from(side, angles));
  const double neck_z = model.lengths().neck_offset_z;
  const int h = panel.rows / 2;
  draw_projection(panel, cv::Rect(0, 0, panel.cols, h), arms, neck_z, true, "arms (front)");
  draw_projection(panel, cv::Rect(0, h, panel.cols, panel.rows - h), arms, neck_z, false, "arms (side)");
  cv::line(panel, cv::Point(0, h), cv::Point(panel.cols, h), cv::Scalar(80, 80, 80), 1);
}

}  // namespace startle::video
