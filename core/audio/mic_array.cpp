#include "core/audio/mic_array.hpp"

#include <cmath>
#include <numbers>

#include "core/util/angles.hpp"

namespace startle::audio {

MicArray MicArray::nao_default() {
  MicArray m;
  m.positions[kMicFront] = {0.0489, 0.0, 0.076};
  m.positions[kMicRear] = {-0.046, 0.0, 0.0814};
  m.positions[kMicLeft] = {-0.0195, 0.0606, 0.0331};
  m.positions[kMicRight] = {-0.0195, -0.0606, 0.0331};
  return m;
}

Eigen::Vector3d MicArray::centroid() const {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : positions) c += p;
  return c / static_cast<double>(positions.size());
}

double MicArray::aperture() const {
  double d = 0;
  for (const auto& a : positions)
    for (const auto& b : positions) d = std::max(d, (a - b).norm());
  return d;
}

Eigen::Vector3d direction_vector(double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * std::numbers::pi / 180.0, el = elevation_deg * std::numbers::pi / 180.0;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

double wrap_azimuth_deg(double a) {
  return util::wrap_degrees(a);
}

double azimuth_error_deg(double a, double b) { return std::abs(wrap_azimuth_deg(a - b)); }

}  // namespace startle::audio
