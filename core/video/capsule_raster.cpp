#include "core/video/capsule_raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/video/video_error.hpp"

namespace startle::video {
namespace {

using Eigen::Vector3d;

// First positive root of |o + t d - centre|^2 = r^2 (d unit).
std::optional<double> ray_sphere(const Vector3d& o, const Vector3d& d, const Vector3d& centre, double r) {
  const Vector3d oc = o - centre;
  const double b = d.dot(oc);
  const double h = b * b - (oc.squaredNorm() - r * r);
  if (h < 0) return std::nullopt;
  const double s = std::sqrt(h);
  if (-b - s > 0) return -b - s;
  if (-b + s > 0) return -b + s;  // the origin is inside
  return std::nullopt;
}

cv::Vec3f mix(const cv::Vec3f& a, const cv::Vec3f& b, float t) { return a * (1 - t) + b * t; }

struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // inclusive
  bool contains(int x, int y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

}  // namespace

std::optional<double> ray_capsule(const Vector3d& o, const Vector3d& d, const Capsule& c) {
  {
    // Cheap rejection: the ray misses the sphere around the whole capsule.
    const Vector3d oc = o - 0.5 * (c.a + c.b);
    const double reach = 0.5 * (c.b - c.a).norm() + c.radius;
    const double b = d.dot(oc);
    if (b * b - (oc.squaredNorm() - reach * reach) < 0) return std::nullopt;
  }
  // The capsule is the union of a finite cylinder's side and the two end spheres: the first
  // entry into the union is the nearest of the three entries.
  std::optional<double> best = ray_sphere(o, d, c.a, c.radius);
  if (auto t = ray_sphere(o, d, c.b, c.radius); t && (!best || *t < *best)) best = t;
  const Vector3d ba = c.b - c.a, oa = o - c.a;
  const double baba = ba.squaredNorm();
  if (baba < 1e-18) return best;
  const double bard = ba.dot(d), baoa = ba.dot(oa);
  const double A = baba - bard * bard;  // |ba|^2 sin^2 of the ray-axis angle
  if (A < 1e-12 * baba) return best;    // the ray runs along the axis: only the ends can be hit
  const double B = baba * d.dot(oa) - baoa * bard;
  const double C = baba * oa.squaredNorm() - baoa * baoa - c.radius * c.radius * baba;
  const double h = B * B - A * C;
  if (h < 0) return best;
  const double t = (-B - std::sqrt(h)) / A;
  const double y = baoa + t * bard;  // where along the axis (0 .. baba) the side is hit
  if (t > 0 && y > 0 && y < baba && (!best || t < *best)) best = t;
  return best;
}

Vector3d capsule_normal(const Vector3d& p, const Capsule& c) {
  const Vector3d ba = c.b - c.a;
  const double baba = ba.squaredNorm();
  const double s = baba < 1e-18 ? 0.0 : std::clamp((p - c.a).dot(ba) / baba, 0.0, 1.0);
  const Vector3d n = p - (c.a + s * ba);
  const double len = n.norm();
  return len > 0 ? Vector3d(n / len) : Vector3d(0, 0, 1);
}

CapsuleRaster::CapsuleRaster(const SceneCamera& camera, const Backdrop& backdrop) : camera_(camera) {
  if (camera.width < 16 || camera.height < 16 || camera.width > 4096 || camera.height > 4096)
    throw VideoError("stimulus camera: image size must be 16..4096 pixels");
  if (!(camera.vfov_deg > 5 && camera.vfov_deg < 120)) throw VideoError("stimulus camera: field of view must be 5..120 degrees");
  const Vector3d forward = camera.target - camera.position;
  if (forward.norm() < 1e-6) throw VideoError("stimulus camera: position and target coincide");
  const Vector3d f = forward.normalized();
  Vector3d right = f.cross(Vector3d::UnitZ());
  if (right.norm() < 1e-6) throw VideoError("stimulus camera: looking straight up or down");
  right.normalize();
  const Vector3d down = f.cross(right);
  world_from_camera_.col(0) = right;
  world_from_camera_.col(1) = down;
  world_from_camera_.col(2) = f;
  focal_px_ = 0.5 * camera.height / std::tan(0.5 * camera.vfov_deg * M_PI / 180.0);
  // Light from the camera's upper left, a weaker fill from its right.
  key_light_ = (-0.55 * f - 0.6 * right + 0.85 * Vector3d::UnitZ()).normalized();
  fill_light_ = (-0.8 * f + 0.7 * right + 0.15 * Vector3d::UnitZ()).normalized();

  rays_.resize(static_cast<std::size_t>(camera.width) * camera.height);
  backdrop_.create(camera.height, camera.width, CV_32FC3);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Vector3d d = ray_through(x + 0.5, y + 0.5);
      rays_[static_cast<std::size_t>(y) * camera.width + x] = d;
      cv::Vec3f colour = mix(backdrop.sky_top, backdrop.sky_bottom, static_cast<float>(y) / camera.height);
      if (d.z() < -1e-6 && camera.position.z() > backdrop.floor_z) {
        const double t = (backdrop.floor_z - camera.position.z()) / d.z();
        const Vector3d p = camera.position + t * d;
        const double dist = (p.head<2>() - backdrop.shadow_centre).norm();
        cv::Vec3f floor = mix(backdrop.floor_near, backdrop.floor_far, static_cast<float>(std::min(1.0, t / 6.0)));
        const double sigma = backdrop.shadow_radius_m;
        floor *= static_cast<float>(1.0 - 0.42 * std::exp(-dist * dist / (2 * sigma * sigma)));
        // The floor fades into the wall colour far away, so there is no hard horizon line.
        colour = mix(floor, colour, static_cast<float>(std::clamp((t - 3.0) / 5.0, 0.0, 1.0)));
      }
      backdrop_.at<cv::Vec3f>(y, x) = colour;
    }
  }
}

Vector3d CapsuleRaster::ray_through(double x, double y) const {
  const Vector3d local((x - 0.5 * camera_.width) / focal_px_, (y - 0.5 * camera_.height) / focal_px_, 1.0);
  return (world_from_camera_ * local).normalized();
}

Eigen::Vector2d CapsuleRaster::project(const Vector3d& p) const {
  const Vector3d q = world_from_camera_.transpose() * (p - camera_.position);
  return {0.5 * camera_.width + focal_px_ * q.x() / q.z(), 0.5 * camera_.height + focal_px_ * q.y() / q.z()};
}

double CapsuleRaster::depth(const Vector3d& p) const { return (world_from_camera_.transpose() * (p - camera_.position)).z(); }

cv::Vec3f CapsuleRaster::shade(const Capsule& c, const Vector3d& point, const Vector3d& ray) const {
  const Vector3d n = capsule_normal(point, c);
  const Vector3d view = -ray;
  const double key = std::max(0.0, n.dot(key_light_));
  const double fill = std::max(0.0, n.dot(fill_light_));
  const double spec = std::pow(std::max(0.0, n.dot((key_light_ + view).normalized())), 48.0);
  const double rim = std::pow(1.0 - std::max(0.0, n.dot(view)), 3.0);
  const float diffuse = static_cast<float>(0.26 + 0.70 * key + 0.22 * fill);
  cv::Vec3f out = c.colour * diffuse + cv::Vec3f::all(static_cast<float>(c.specular * spec + 0.10 * rim));
  for (int k = 0; k < 3; ++k) out[k] = std::clamp(out[k], 0.0f, 1.0f);
  return out;
}

cv::Vec3f CapsuleRaster::trace(const std::vector<Capsule>& capsules, const Vector3d& ray, const cv::Vec3f& fallback) const {
  double best = std::numeric_limits<double>::infinity();
  const Capsule* hit = nullptr;
  for (const auto& c : capsules)
    if (auto t = ray_capsule(camera_.position, ray, c); t && *t < best) {
      best = *t;
      hit = &c;
    }
  return hit ? shade(*hit, camera_.position + best * ray, ray) : fallback;
}

cv::Mat CapsuleRaster::render(const std::vector<Capsule>& capsules) const {
  const int w = camera_.width, h = camera_.height;
  cv::Mat1f depth_buf(h, w, std::numeric_limits<float>::infinity());
  cv::Mat1s id_buf(h, w, static_cast<short>(-1));
  std::vector<PixelBox> boxes(capsules.size());
  // Pass 1: per capsule, only the pixels of its on-screen bounding box.
  for (std::size_t i = 0; i < capsules.size() && i < 32000; ++i) {
    const auto& c = capsules[i];
    const double za = depth(c.a), zb = depth(c.b);
    if (std::min(za, zb) <= c.radius + 1e-3) continue;  // behind or at the camera: not drawn
    // Perspective widens a sphere's outline off the axis: a generous margin keeps it inside.
    const double r_px = 1.35 * focal_px_ * c.radius / (std::min(za, zb) - c.radius) + 2;
    const auto pa = project(c.a), pb = project(c.b);
    PixelBox box{std::max(0, static_cast<int>(std::floor(std::min(pa.x(), pb.x()) - r_px))),
                 std::max(0, static_cast<int>(std::floor(std::min(pa.y(), pb.y()) - r_px))),
                 std::min(w - 1, static_cast<int>(std::ceil(std::max(pa.x(), pb.x()) + r_px))),
                 std::min(h - 1, static_cast<int>(std::ceil(std::max(pa.y(), pb.y()) + r_px)))};
    boxes[i] = box;
    for (int y = box.y0; y <= box.y1; ++y) {
      float* dr = depth_buf.ptr<float>(y);
      short* ir = id_buf.ptr<short>(y);
      for (int x = box.x0; x <= box.x1; ++x) {
        const auto t = ray_capsule(camera_.position, rays_[static_cast<std::size_t>(y) * w + x], c);
        if (t && *t < dr[x]) {
          dr[x] = static_cast<float>(*t);
          ir[x] = static_cast<short>(i);
        }
      }
    }
  }
  // Pass 2: shade the nearest hit of every pixel over the backdrop.
  cv::Mat colour = backdrop_.clone();
  for (int y = 0; y < h; ++y) {
    const short* ir = id_buf.ptr<short>(y);
    const float* dr = depth_buf.ptr<float>(y);
    auto* out = colour.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      if (ir[x] < 0) continue;
      const auto& ray = rays_[static_cast<std::size_t>(y) * w + x];
      out[x] = shade(capsules[static_cast<std::size_t>(ir[x])], camera_.position + static_cast<double>(dr[x]) * ray, ray);
    }
  }
  // Pass 3: where neighbouring pixels see different things (silhouettes and overlaps), the
  // average of four sub-pixel rays, tracing only the capsules whose box holds the pixel.
  std::vector<Capsule> local;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const short id = id_buf(y, x);
      const bool edge = (x + 1 < w && id_buf(y, x + 1) != id) || (x > 0 && id_buf(y, x - 1) != id) ||
                        (y + 1 < h && id_buf(y + 1, x) != id) || (y > 0 && id_buf(y - 1, x) != id);
      if (!edge) continue;
      local.clear();
      for (std::size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i].contains(x, y)) local.push_back(capsules[i]);
      cv::Vec3f sum(0, 0, 0);
      const cv::Vec3f back = backdrop_.at<cv::Vec3f>(y, x);
      for (double dy : {0.25, 0.75})
        for (double dx : {0.25, 0.75}) sum += trace(local, ray_through(x + dx, y + dy), back);
      colour.at<cv::Vec3f>(y, x) = sum * 0.25f;
    }
  }
  cv::Mat out8;
  colour.convertTo(out8, CV_8UC3, 255.0);
  return out8;
}

}  // namespace startle::video
