// A small ray-casting renderer for scenes made of capsules (a segment swept by a sphere; a
// sphere is a capsule of zero length): what the stimulus video draws NAO's body with. A pinhole
// camera looks at the scene over a backdrop (sky gradient, floor plane with a soft contact
// shadow); each capsule is lit by a key and a fill light with a specular highlight; silhouette
// pixels are supersampled 2x2 so edges are smooth. Everything is in metres, z up.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace startle::video {

struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.01;
  cv::Vec3f colour{0.9f, 0.9f, 0.9f};  // BGR albedo, 0..1
  float specular = 0.35f;              // strength of the highlight
};

struct SceneCamera {
  Eigen::Vector3d position{1.5, 0.8, 0.3};
  Eigen::Vector3d target{0, 0, 0};
  double vfov_deg = 30;
  int width = 1280, height = 720;
};

struct Backdrop {
  double floor_z = -0.333;                       // the floor plane
  Eigen::Vector2d shadow_centre{0, 0};           // soft contact shadow on the floor …
  double shadow_radius_m = 0.16;                 // … its 1-sigma radius
  cv::Vec3f sky_top{0.86f, 0.80f, 0.74f}, sky_bottom{0.95f, 0.93f, 0.91f};  // BGR
  cv::Vec3f floor_near{0.62f, 0.66f, 0.70f}, floor_far{0.86f, 0.87f, 0.88f};
};

// Distance along the unit ray (origin o, direction d) to its first hit of the capsule's surface,
// nullopt for a miss or a hit behind the origin.
std::optional<double> ray_capsule(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Capsule& c);

// The outward surface normal at point p on (or near) the capsule's surface.
Eigen::Vector3d capsule_normal(const Eigen::Vector3d& p, const Capsule& c);

class CapsuleRaster {
 public:
  // Precomputes every pixel's ray and the backdrop (they do not change between frames).
  CapsuleRaster(const SceneCamera& camera, const Backdrop& backdrop);

  cv::Mat render(const std::vector<Capsule>& capsules) const;  // CV_8UC3 BGR, camera size

  // Pixel coordinates (x right, y down; pixel centres at +0.5) of a world point in front of the
  // camera, and its depth along the viewing axis.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  double depth(const Eigen::Vector3d& p) const;
  double focal_px() const { return focal_px_; }

 private:
  Eigen::Vector3d ray_through(double x, double y) const;  // unit world direction
  cv::Vec3f shade(const Capsule& c, const Eigen::Vector3d& point, const Eigen::Vector3d& ray) const;
  // Colour of the first capsule the ray hits, or `fallback`.
  cv::Vec3f trace(const std::vector<Capsule>& capsules, const Eigen::Vector3d& ray, const cv::Vec3f& fallback) const;

  SceneCamera camera_;
  Eigen::Matrix3d world_from_camera_;  // columns: right, down, forward
  double focal_px_ = 1;
  std::vector<Eigen::Vector3d> rays_;  // per pixel, row-major
  cv::Mat backdrop_;                   // CV_32FC3
  Eigen::Vector3d key_light_, fill_light_;
};

}  // namespace startle::video
