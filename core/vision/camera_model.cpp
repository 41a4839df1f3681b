#include "core/vision/camera_model.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace startle::vision {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

void check(const CameraModel& c) {
  if (c.width <= 0 || c.height <= 0)
    throw std::invalid_argument("camera model: image size " + std::to_string(c.width) + "x" + std::to_string(c.height) + " is not positive");
  if (!(c.hfov_deg > 0 && c.hfov_deg < 180 && c.vfov_deg > 0 && c.vfov_deg < 180))
    throw std::invalid_argument("camera model: field of view must be in (0, 180) degrees");
}
}  // namespace

CameraModel CameraModel::with_size(int image_width, int image_height) const {
  CameraModel c = *this;
  c.width = image_width;
  c.height = image_height;
  check(c);
  return c;
}

double CameraModel::fx() const {
  check(*this);
  return width / 2.0 / std::tan(hfov_deg * kDeg / 2);
}

double CameraModel::fy() const {
  check(*this);
  return height / 2.0 / std::tan(vfov_deg * kDeg / 2);
}

double CameraModel::bearing_deg(double x_pixel) const { return std::atan((width / 2.0 - x_pixel) / fx()) / kDeg; }

double CameraModel::elevation_deg(double y_pixel) const { return std::atan((height / 2.0 - y_pixel) / fy()) / kDeg; }

double CameraModel::x_for_bearing(double bearing) const { return width / 2.0 - fx() * std::tan(bearing * kDeg); }

}  // namespace startle::vision
