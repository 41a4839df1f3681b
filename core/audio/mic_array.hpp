// Geometry of the robot's microphone array (NAO's four head microphones by default) in the
// head frame: x forward, y to the robot's left, z up, metres.
#pragma once
#include <Eigen/Core>
#include <array>
#include <string>

namespace startle::audio {

inline constexpr double kSpeedOfSound = 343.0;  // m/s at ~20 °C

enum MicIndex : int { kMicFront = 0, kMicRear = 1, kMicLeft = 2, kMicRight = 3 };

struct MicArray {
  std::array<Eigen::Vector3d, 4> positions;  // head frame, m: front, rear, left, right

  // NAO head 4.0 / 3.3 positions relative to the HeadPitch frame, from Aldebaran's
  // "Microphones" page, http://doc.aldebaran.com/1-14/family/robots/microphone_robot.html
  // (copied into ../shared/docs/nao.md §2.1). UNVERIFIED for V5/V6 heads: override them with
  // the `audio.mic_positions` config value once measured on the robot.
  static MicArray nao_default();

  Eigen::Vector3d centroid() const;
  // Largest distance between two microphones (bounds every TDOA).
  double aperture() const;
};

inline constexpr const char* kMicNames[4] = {"front", "rear", "left", "right"};

// Unit vector pointing towards (azimuth, elevation): 0° = front, positive azimuth = left.
Eigen::Vector3d direction_vector(double azimuth_deg, double elevation_deg);
// Azimuth wrapped to (−180, 180].
double wrap_azimuth_deg(double azimuth_deg);
// Smallest absolute angle between two azimuths, in [0, 180].
double azimuth_error_deg(double a_deg, double b_deg);

}  // namespace startle::audio
