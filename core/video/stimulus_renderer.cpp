#include "core/video/stimulus_renderer.hpp"

#include <cmath>

#include "core/video/nao_body.hpp"
#include "core/video/video_error.hpp"

namespace startle::video {

SceneCamera stimulus_camera(const StimulusOptions& o) {
  if (!(o.camera_distance_m >= 0.5 && o.camera_distance_m <= 10)) throw VideoError("stimulus camera distance must be 0.5..10 m");
  if (!(std::abs(o.camera_elevation_deg) <= 80)) throw VideoError("stimulus camera elevation must be -80..80 degrees");
  SceneCamera c;
  c.width = o.width;
  c.height = o.height;
  c.vfov_deg = o.camera_fov_deg;
  // Between the feet and the top of the head, a little above the middle, so raised arms stay in view.
  c.target = Eigen::Vector3d(0, 0, -0.03);
  const double az = o.camera_azimuth_deg * M_PI / 180, el = o.camera_elevation_deg * M_PI / 180;
  c.position = c.target + o.camera_distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  return c;
}

StimulusRenderer::StimulusRenderer(const TrialTimeline& timeline, kinematics::NaoModel model, const StimulusOptions& options)
    : tl_(timeline), model_(std::move(model)), raster_(stimulus_camera(options), [] {
        Backdrop b;
        b.floor_z = kNaoFloorZ;
        return b;
      }()) {}

cv::Mat StimulusRenderer::render(double t) const { return raster_.render(pose_nao_body(model_, tl_.angles_at(t)).capsules); }

}  // namespace startle::video
