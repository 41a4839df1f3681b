// SimRobot's camera: composes the view for a head direction from real photos of objects placed
// at azimuths around the robot (pinhole projection, scaled by distance, standing on the floor)
// over a plain room background.
#pragma once
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace startle::robot {

struct SceneObjectSpec {
  std::string object;               // what it is (dog|window|human|door|television): ground truth only
  std::filesystem::path photo;      // any image OpenCV reads
  cv::Rect2d crop{0, 0, 1, 1};      // part of the photo to use, as fractions of its width/height
  double azimuth_deg = 0;           // around the robot, + = left, 0 = straight ahead at trial start
  double distance_m = 2;
  double height_m = 0.6;            // real height of the cropped photo
  double base_height_m = 0;         // height of its bottom edge above the floor
};

struct CameraSpec {
  int width = 640, height = 480;
  double hfov_deg = 60.9, vfov_deg = 47.6;
  double camera_height_m = 0.46;    // NAO's top camera when standing
};

struct SceneCameraSpec {
  CameraSpec camera;
  cv::Scalar wall_bgr{196, 204, 210};
  cv::Scalar floor_bgr{96, 120, 150};
  std::vector<SceneObjectSpec> objects;
};

class SceneCamera {
 public:
  // Loads and crops every photo now; throws std::runtime_error for a missing/unreadable photo or a
  // bad crop/size.
  explicit SceneCamera(SceneCameraSpec spec);

  // The image seen looking at `view_azimuth_deg` (body yaw + head yaw) with `pitch_rad` (+ = down).
  cv::Mat render(double view_azimuth_deg, double pitch_rad = 0) const;

  // Horizontal pixel of a direction in a view (may lie outside the image), for tests.
  double column_of(double azimuth_deg, double view_azimuth_deg) const;
  const SceneCameraSpec& spec() const { return spec_; }

 private:
  SceneCameraSpec spec_;
  std::vector<cv::Mat> photos_;  // cropped
  double fx_, fy_;
};

}  // namespace startle::robot
