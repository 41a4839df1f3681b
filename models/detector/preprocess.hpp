// Image -> network input: letterbox (aspect kept, padded) or stretch resize, then the model's
// channel order and mean/std normalisation into a 1x3xHxW float blob; and the inverse box map.
#pragma once
#include <array>
#include <opencv2/core.hpp>

namespace startle::detector {

// input = original * scale + pad, per axis.
struct InputTransform {
  double scale_x = 1, scale_y = 1;
  double pad_x = 0, pad_y = 0;
  cv::Rect2f to_original(const cv::Rect2f& input_box) const;
};

// Ultralytics letterbox: scale = min(W/w, H/h), size rounded, padding split (pad - 0.1 / pad + 0.1
// rounding) when centred, else all on the right/bottom.
cv::Mat letterbox(const cv::Mat& bgr, cv::Size target, int pad_value, bool centre, InputTransform& transform);
cv::Mat stretch(const cv::Mat& bgr, cv::Size target, InputTransform& transform);

// 8-bit BGR image -> 1x3xHxW float32: value = (pixel - mean[c]) / std[c] in the fed order.
cv::Mat make_blob(const cv::Mat& bgr, bool rgb, const std::array<float, 3>& mean, const std::array<float, 3>& std);

}  // namespace startle::detector
