#include "models/detector/preprocess.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace startle::detector {

cv::Rect2f InputTransform::to_original(const cv::Rect2f& b) const {
  const double x1 = (b.x - pad_x) / scale_x, y1 = (b.y - pad_y) / scale_y;
  const double x2 = (b.x + b.width - pad_x) / scale_x, y2 = (b.y + b.height - pad_y) / scale_y;
  return {static_cast<float>(x1), static_cast<float>(y1), static_cast<float>(x2 - x1), static_cast<float>(y2 - y1)};
}

cv::Mat letterbox(const cv::Mat& bgr, cv::Size target, int pad_value, bool centre, InputTransform& t) {
  const double r = std::min(static_cast<double>(target.width) / bgr.cols, static_cast<double>(target.height) / bgr.rows);
  const int nw = std::max(1, static_cast<int>(std::lround(bgr.cols * r)));
  const int nh = std::max(1, static_cast<int>(std::lround(bgr.rows * r)));
  cv::Mat resized;
  if (nw != bgr.cols || nh != bgr.rows) cv::resize(bgr, resized, {nw, nh}, 0, 0, cv::INTER_LINEAR);
  else resized = bgr;
  int top = 0, left = 0;
  if (centre) {
    top = static_cast<int>(std::lround((target.height - nh) / 2.0 - 0.1));
    left = static_cast<int>(std::lround((target.width - nw) / 2.0 - 0.1));
  }
  const int bottom = target.height - nh - top, right = target.width - nw - left;
  cv::Mat out;
  cv::copyMakeBorder(resized, out, top, bottom, left, right, cv::BORDER_CONSTANT, cv::Scalar::all(pad_value));
  t.scale_x = static_cast<double>(nw) / bgr.cols;
  t.scale_y = static_cast<double>(nh) / bgr.rows;
  t.pad_x = left;
  t.pad_y = top;
  return out;
}

cv::Mat stretch(const cv::Mat& bgr, cv::Size target, InputTransform& t) {
  cv::Mat out;
  cv::resize(bgr, out, target, 0, 0, cv::INTER_LINEAR);
  t.scale_x = static_cast<double>(target.width) / bgr.cols;
  t.scale_y = static_cast<double>(target.height) / bgr.rows;
  t.pad_x = t.pad_y = 0;
  return out;
}

cv::Mat make_blob(const cv::Mat& bgr, bool rgb, const std::array<float, 3>& mean, const std::array<float, 3>& std) {
  CV_Assert(bgr.type() == CV_8UC3);
  const int h = bgr.rows, w = bgr.cols;
  const int sizes[] = {1, 3, h, w};
  cv::Mat blob(4, sizes, CV_32F);
  float* planes[3];
  for (int c = 0; c < 3; ++c) planes[c] = blob.ptr<float>() + static_cast<std::size_t>(c) * h * w;
  float scale[3], offset[3];
  for (int c = 0; c < 3; ++c) {
    scale[c] = 1.f / std[c];
    offset[c] = -mean[c] / std[c];
  }
  for (int y = 0; y < h; ++y) {
    const auto* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        const int src = rgb ? 2 - c : c;  // fed channel c comes from BGR channel src
        planes[c][y * w + x] = row[x][src] * scale[c] + offset[c];
      }
    }
  }
  return blob;
}

}  // namespace startle::detector
