#include "models/detector/yolo_labels.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "models/detector/detector.hpp"

namespace startle::detector {

std::vector<YoloLabel> read_yolo_labels(const std::filesystem::path& file, cv::Size size, int class_count) {
  std::vector<YoloLabel> out;
  std::ifstream in(file);
  if (!in) return out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream s(line);
    double id = -1, cx, cy, w, h;
    if (!(s >> id >> cx >> cy >> w >> h) || id != std::floor(id))
      throw DetectorError(file.string() + ":" + std::to_string(number) + ": expected 'class cx cy w h'");
    if (id < 0 || id >= class_count)
      throw DetectorError(file.string() + ":" + std::to_string(number) + ": class " + std::to_string(static_cast<long>(id)) +
                          " outside 0.." + std::to_string(class_count - 1));
    for (double v : {cx, cy, w, h})
      if (!(v >= -0.01 && v <= 1.01)) throw DetectorError(file.string() + ":" + std::to_string(number) + ": values must be normalised 0..1");
    out.push_back({static_cast<int>(id), cv::Rect2f(static_cast<float>((cx - w / 2) * size.width), static_cast<float>((cy - h / 2) * size.height),
                                                    static_cast<float>(w * size.width), static_cast<float>(h * size.height))});
  }
  return out;
}

std::vector<std::filesystem::path> list_images(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) throw DetectorError("not a folder: " + dir.string());
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".bmp")) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace startle::detector
