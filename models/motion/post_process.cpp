#include "models/motion/post_process.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "models/motion/arm_features.hpp"

namespace startle::motion {

Eigen::MatrixXd denoise_still_segments(const Eigen::MatrixXd& coords, double threshold_m, int min_frames) {
  Eigen::MatrixXd out = coords;
  const Eigen::Index n = coords.cols();
  for (Eigen::Index p = 0; p + 3 <= coords.rows(); p += 3) {
    Eigen::Index i = 0;
    while (i < n) {
      Eigen::Index j = i + 1;
      while (j < n && (coords.block(p, j, 3, 1) - coords.block(p, i, 3, 1)).norm() <= threshold_m) ++j;
      if (j - i >= min_frames) {
        const Eigen::Vector3d mean = coords.block(p, i, 3, j - i).rowwise().mean();
        out.block(p, i, 3, j - i).colwise() = mean;
        i = j;
      } else {
        ++i;
      }
    }
  }
  return out;
}

Eigen::MatrixXd gaussian_smooth(const Eigen::MatrixXd& coords, double sigma_frames) {
  if (sigma_frames <= 0 || coords.cols() < 2) return coords;
  const int radius = static_cast<int>(std::ceil(3 * sigma_frames));
  std::vector<double> w(2 * radius + 1);
  for (int k = -radius; k <= radius; ++k) w[k + radius] = std::exp(-0.5 * k * k / (sigma_frames * sigma_frames));
  const Eigen::Index n = coords.cols();
  Eigen::MatrixXd out(coords.rows(), n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::VectorXd acc = Eigen::VectorXd::Zero(coords.rows());
    double total = 0;
    for (int k = -radius; k <= radius; ++k) {
      const Eigen::Index j = i + k;
      if (j < 0 || j >= n) continue;
      acc += w[k + radius] * coords.col(j);
      total += w[k + radius];
    }
    out.col(i) = acc / total;
  }
  return out;
}

Eigen::MatrixXd resample_columns(const Eigen::MatrixXd& m, double fps_in, double fps_out) {
  if (!(fps_in > 0) || !(fps_out > 0) || fps_out > 1000) throw std::invalid_argument("resample: fps out of range");
  if (m.cols() < 2 || std::abs(fps_in - fps_out) < 1e-9) return m;
  const double duration = (m.cols() - 1) / fps_in;
  const Eigen::Index n = static_cast<Eigen::Index>(std::floor(duration * fps_out + 1e-9)) + 1;
  Eigen::MatrixXd out(m.rows(), n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double src = std::min(i / fps_out * fps_in, double(m.cols() - 1));
    const Eigen::Index a = static_cast<Eigen::Index>(std::floor(src));
    const Eigen::Index b = std::min<Eigen::Index>(a + 1, m.cols() - 1);
    const double w = src - a;
    out.col(i) = (1 - w) * m.col(a) + w * m.col(b);
  }
  return out;
}

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

Eigen::Vector2d median_bone_lengths(const Eigen::MatrixXd& coords) {
  std::vector<double> upper, fore;
  for (Eigen::Index i = 0; i < coords.cols(); ++i)
    for (int arm = 0; arm < 2; ++arm) {
      const Eigen::Vector3d e = coords.block<3, 1>(6 * arm, i), w = coords.block<3, 1>(6 * arm + 3, i);
      upper.push_back(e.norm());
      fore.push_back((w - e).norm());
    }
  return {median(upper), median(fore)};
}

Eigen::MatrixXd fix_bone_lengths(const Eigen::MatrixXd& coords, double upper_m, double fore_m) {
  Eigen::MatrixXd out = coords;
  for (Eigen::Index i = 0; i < coords.cols(); ++i)
    for (int arm = 0; arm < 2; ++arm) {
      const Eigen::Vector3d e = coords.block<3, 1>(6 * arm, i), w = coords.block<3, 1>(6 * arm + 3, i);
      const Eigen::Vector3d e_dir = e.norm() > 1e-9 ? Eigen::Vector3d(e.normalized()) : Eigen::Vector3d(0, 1, 0);
      const Eigen::Vector3d e_new = upper_m * e_dir;
      const Eigen::Vector3d f = w - e_new;
      const Eigen::Vector3d f_dir = f.norm() > 1e-9 ? Eigen::Vector3d(f.normalized()) : e_dir;
      out.block<3, 1>(6 * arm, i) = e_new;
      out.block<3, 1>(6 * arm + 3, i) = e_new + fore_m * f_dir;
    }
  return out;
}

Eigen::MatrixXd post_process(const Eigen::MatrixXd& coords, double fps, double output_fps,
                             const PostProcessOptions& options) {
  if (coords.rows() != kCoordCount) throw std::invalid_argument("post_process: expected 12 coordinate rows");
  const Eigen::Vector2d lengths = median_bone_lengths(coords);
  Eigen::MatrixXd m = denoise_still_segments(coords, options.denoise_threshold_m, options.denoise_min_frames);
  m = gaussian_smooth(m, options.smooth_sigma_s * fps);
  m = resample_columns(m, fps, output_fps);
  if (options.fix_bone_lengths) m = fix_bone_lengths(m, lengths(0), lengths(1));
  return m;
}

}  // namespace startle::motion
