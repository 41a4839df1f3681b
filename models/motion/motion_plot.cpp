#include "models/motion/motion_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace startle::motion {

void write_overlay_plot(const std::filesystem::path& png, const PlotSeries& s) {
  const int W = 960, Hh = 540, left = 90, right = 30, top = 50, bottom = 70;
  cv::Mat img(Hh, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double t_max = 1.0, y_min = 1e9, y_max = -1e9;
  for (const auto* group : {&s.real, &s.generated})
    for (const auto& v : *group) {
      if (v.size() == 0) continue;
      t_max = std::max(t_max, (v.size() - 1) / s.fps);
      y_min = std::min(y_min, v.minCoeff());
      y_max = std::max(y_max, v.maxCoeff());
    }
  if (y_min > y_max) y_min = 0, y_max = 1;
  const double pad = 0.05 * std::max(y_max - y_min, 1e-3);
  y_min -= pad;
  y_max += pad;
  t_max = std::ceil(t_max);
  auto px = [&](double t, double y) {
    return cv::Point(static_cast<int>(left + t / t_max * (W - left - right)),
                     static_cast<int>(top + (y_max - y) / (y_max - y_min) * (Hh - top - bottom)));
  };
  const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
  char buf[64];
  for (int i = 0; i <= 5; ++i) {
    const double y = y_min + i * (y_max - y_min) / 5;
    cv::line(img, px(0, y), px(t_max, y), grey, 1);
    std::snprintf(buf, sizeof buf, "%.2f", y);
    cv::putText(img, buf, px(0, y) + cv::Point(-70, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  for (int t = 0; t <= static_cast<int>(t_max); ++t) {
    cv::line(img, px(t, y_min), px(t, y_max), grey, 1);
    std::snprintf(buf, sizeof buf, "%d", t);
    cv::putText(img, buf, px(t, y_min) + cv::Point(-5, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, px(0, y_max), px(t_max, y_min), black, 1);
  auto draw = [&](const std::vector<Eigen::VectorXd>& group, const cv::Scalar& colour, int thickness) {
    for (const auto& v : group) {
      std::vector<cv::Point> pts;
      for (Eigen::Index i = 0; i < v.size(); ++i) pts.push_back(px(i / s.fps, v(i)));
      if (pts.size() > 1) cv::polylines(img, pts, false, colour, thickness, cv::LINE_AA);
    }
  };
  const cv::Scalar blue(200, 90, 20), red(40, 40, 220);
  draw(s.real, blue, 1);
  draw(s.generated, red, 2);
  cv::putText(img, s.title, cv::Point(left, 32), cv::FONT_HERSHEY_SIMPLEX, 0.7, black, 2, cv::LINE_AA);
  cv::putText(img, "time [s]", cv::Point(W / 2 - 30, Hh - 18), cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, s.y_label, cv::Point(left, Hh - 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  cv::line(img, cv::Point(W - 260, 25), cv::Point(W - 230, 25), blue, 2);
  cv::putText(img, "real (held-out)", cv::Point(W - 222, 30), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  cv::line(img, cv::Point(W - 260, 42), cv::Point(W - 230, 42), red, 2);
  cv::putText(img, "generated", cv::Point(W - 222, 47), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  if (!png.parent_path().empty()) std::filesystem::create_directories(png.parent_path());
  if (!cv::imwrite(png.string(), img)) throw std::runtime_error(png.string() + ": cannot write PNG");
}

}  // namespace startle::motion
