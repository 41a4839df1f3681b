#include "core/robot/scene_camera.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/util/angles.hpp"

namespace startle::robot {
namespace {
constexpr double kDeg = M_PI / 180.0;
using util::wrap_degrees;
}  // namespace

SceneCamera::SceneCamera(SceneCameraSpec spec) : spec_(std::move(spec)) {
  const auto& c = spec_.camera;
  if (c.width < 16 || c.height < 16 || c.width > 4096 || c.height > 4096)
    throw std::runtime_error("camera size must be 16..4096 pixels");
  if (!(c.hfov_deg > 1 && c.hfov_deg < 170 && c.vfov_deg > 1 && c.vfov_deg < 170))
    throw std::runtime_error("camera field of view must be 1..170 degrees");
  fx_ = (c.width / 2.0) / std::tan(c.hfov_deg / 2 * kDeg);
  fy_ = (c.height / 2.0) / std::tan(c.vfov_deg / 2 * kDeg);
  for (const auto& o : spec_.objects) {
    if (!(o.distance_m > 0.1) || !(o.height_m > 0.01) || !std::isfinite(o.azimuth_deg))
      throw std::runtime_error("scene object \"" + o.object + "\": distance must be > 0.1 m, height > 0.01 m");
    const cv::Mat img = cv::imread(o.photo.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw std::runtime_error("scene object \"" + o.object + "\": cannot read photo " + o.photo.string());
    const cv::Rect2d& f = o.crop;
    if (!(f.x >= 0 && f.y >= 0 && f.width > 0 && f.height > 0 && f.x + f.width <= 1.0 + 1e-9 && f.y + f.height <= 1.0 + 1e-9))
      throw std::runtime_error("scene object \"" + o.object + "\": crop must lie inside [0,1]x[0,1]");
    const cv::Rect r(static_cast<int>(f.x * img.cols), static_cast<int>(f.y * img.rows),
                     std::max(1, static_cast<int>(f.width * img.cols)), std::max(1, static_cast<int>(f.height * img.rows)));
    photos_.push_back(img(r & cv::Rect(0, 0, img.cols, img.rows)).clone());
  }
}

double SceneCamera::column_of(double azimuth_deg, double view_azimuth_deg) const {
  const double rel = wrap_degrees(azimuth_deg - view_azimuth_deg);
  if (std::fabs(rel) >= 89.0) return rel > 0 ? -1e9 : 1e9;
  return spec_.camera.width / 2.0 - fx_ * std::tan(rel * kDeg);  // + azimuth (left) is smaller x
}

cv::Mat SceneCamera::render(double view_azimuth_deg, double pitch_rad) const {
  const auto& c = spec_.camera;
  const double cy = c.height / 2.0 - fy_ * std::tan(pitch_rad);  // looking down moves the scene up
  cv::Mat out(c.height, c.width, CV_8UC3, spec_.wall_bgr);
  // The floor is where rays meet the ground; far away it tends to the horizon at cy. Fade the wall
  // into the floor a few metres out so the room has a visible wall/floor edge.
  const int wall_foot = std::clamp(static_cast<int>(std::lround(cy + fy_ * c.camera_height_m / 3.5)), 0, c.height);
  if (wall_foot < c.height) out.rowRange(wall_foot, c.height).setTo(spec_.floor_bgr);

  // Far objects first, so near ones cover them.
  std::vector<std::size_t> order(photos_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return spec_.objects[a].distance_m > spec_.objects[b].distance_m;
  });
  for (const auto i : order) {
    const auto& o = spec_.objects[i];
    const cv::Mat& photo = photos_[i];
    const double rel = wrap_degrees(o.azimuth_deg - view_azimuth_deg);
    if (std::fabs(rel) > 80.0) continue;
    const double h = fy_ * o.height_m / o.distance_m;
    const double w = h * photo.cols / photo.rows;
    const double x_centre = column_of(o.azimuth_deg, view_azimuth_deg);
    const double y_bottom = cy + fy_ * (c.camera_height_m - o.base_height_m) / o.distance_m;
    const cv::Rect target(static_cast<int>(std::lround(x_centre - w / 2)), static_cast<int>(std::lround(y_bottom - h)),
                          std::max(1, static_cast<int>(std::lround(w))), std::max(1, static_cast<int>(std::lround(h))));
    const cv::Rect visible = target & cv::Rect(0, 0, c.width, c.height);
    if (visible.area() <= 0 || target.width > 8 * c.width || target.height > 8 * c.height) continue;
    cv::Mat scaled;
    cv::resize(photo, scaled, target.size(), 0, 0, target.width < photo.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    scaled(visible - target.tl()).copyTo(out(visible));
  }
  return out;
}

}  // namespace startle::robot
