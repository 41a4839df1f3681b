// Reading a YOLO-format labelled image folder: images/<stem>.jpg with labels/<stem>.txt holding
// "class cx cy w h" lines normalised to the image size.
#pragma once
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace startle::detector {

struct YoloLabel {
  int class_id = 0;
  cv::Rect2f box;  // pixels
};

// Missing file: no objects. Malformed lines or ids outside [0, class_count) throw DetectorError.
std::vector<YoloLabel> read_yolo_labels(const std::filesystem::path& file, cv::Size image_size, int class_count);

// Image files (.jpg/.jpeg/.png/.bmp) in a folder, sorted by name.
std::vector<std::filesystem::path> list_images(const std::filesystem::path& dir);

}  // namespace startle::detector
