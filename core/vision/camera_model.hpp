// NAO's top camera as a pinhole: focal lengths from the field of view (60.9 x 47.6 deg, nao.md)
// and the image size, so a pixel column gives a bearing relative to the optical axis.
// Angles: degrees, positive to the left (counter-clockwise seen from above, like NAO's HeadYaw)
// and up.
#pragma once

namespace startle::vision {

struct CameraModel {
  double hfov_deg = 60.9, vfov_deg = 47.6;
  int width = 640, height = 480;

  // The same lens at another resolution (the image a capture actually returned).
  CameraModel with_size(int image_width, int image_height) const;
  double fx() const;  // pixels
  double fy() const;
  // Bearing of the ray through column x (continuous pixel coordinate, 0 = left edge of the image).
  double bearing_deg(double x_pixel) const;
  double elevation_deg(double y_pixel) const;
  double x_for_bearing(double bearing_deg) const;  // inverse of bearing_deg
};

}  // namespace startle::vision
