// A PNG overlaying real and generated trajectories of one coordinate over time (like the
// paper's Fig. 7a), drawn with OpenCV.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace startle::motion {

struct PlotSeries {
  std::vector<Eigen::VectorXd> real, generated;  // values per frame
  double fps = 15.0;
  std::string title, y_label;
};

// Throws std::runtime_error if the file cannot be written.
void write_overlay_plot(const std::filesystem::path& png, const PlotSeries& series);

}  // namespace startle::motion
