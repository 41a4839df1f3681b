#include "models/sound/eval/confusion_image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace startle::sound::eval {

void write_confusion_png(const Metrics& m, const std::filesystem::path& file) {
  const int k = static_cast<int>(m.classes.size());
  const int cell = 44, left = 150, top = 150, pad = 10;
  cv::Mat img(top + k * cell + pad, left + k * cell + pad, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  for (int r = 0; r < k; ++r) {
    int row_total = 0;
    for (int c = 0; c < k; ++c) row_total += m.confusion[r][c];
    for (int c = 0; c < k; ++c) {
      const double share = row_total ? static_cast<double>(m.confusion[r][c]) / row_total : 0.0;
      const int shade = static_cast<int>(255 * (1 - share));
      const cv::Rect box(left + c * cell, top + r * cell, cell, cell);
      cv::rectangle(img, box, r == c ? cv::Scalar(shade, 255, shade) : cv::Scalar(shade, shade, 255), cv::FILLED);
      cv::rectangle(img, box, cv::Scalar(180, 180, 180), 1);
      if (m.confusion[r][c])
        cv::putText(img, std::to_string(m.confusion[r][c]), {box.x + 8, box.y + 28}, font, 0.5, share > 0.6 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0), 1,
                    cv::LINE_AA);
    }
    cv::putText(img, m.classes[r], {4, top + r * cell + 27}, font, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  // Column labels, written horizontally into a strip and rotated to read bottom-up.
  cv::Mat strip(cell * k, top - 4, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int c = 0; c < k; ++c) cv::putText(strip, m.classes[c], {4, c * cell + 27}, font, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  rotated.copyTo(img(cv::Rect(left, 0, rotated.cols, rotated.rows)));
  cv::putText(img, "true \\ predicted", {4, top - 10}, font, 0.42, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  if (!cv::imwrite(file.string(), img)) throw std::runtime_error(file.string() + ": cannot write PNG");
}

}  // namespace startle::sound::eval
