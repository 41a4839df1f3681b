// The frozen backbone of `startle train detector`: the detector's ONNX model run by OpenCV DNN up
// to the tensors its sidecar names in `nanodet.features` (the maps NanoDet's own head reads), and
// a compact per-image cache of them (half precision, cell-major) with the image's cell targets,
// so training never runs the backbone again.
#pragma once
#include <Eigen/Core>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <vector>

#include "models/detector/detector_spec.hpp"
#include "models/detector/head/target_assignment.hpp"

namespace startle::detector::train {

class BackboneFeatures {
 public:
  // Throws DetectorError when the model is missing or cannot be read, the sidecar names no
  // feature tensors, or the tensors are not one C-channel map per stride.
  explicit BackboneFeatures(const DetectorSpec& backbone);
  // Per level a channels x cells matrix (the level's tensors stacked along channels) (column = one cell, row-major cell order) of an 8-bit
  // BGR image already resized to the input size.
  std::vector<Eigen::MatrixXf> run(const cv::Mat& input_bgr) const;
  const std::vector<head::LevelGrid>& grids() const { return grids_; }
  // Channels each level's map has (its tensors' channels added up), and per tensor.
  const std::vector<int>& channels() const { return channels_; }
  const std::vector<std::vector<int>>& tensor_channels() const { return tensor_channels_; }
  const DetectorSpec& spec() const { return spec_; }

 private:
  std::vector<Eigen::MatrixXf> forward_maps(const cv::Mat& input_bgr, std::vector<std::vector<int>>* channels_out) const;
  DetectorSpec spec_;
  std::vector<head::LevelGrid> grids_;
  std::vector<int> channels_;
  std::vector<std::vector<int>> tensor_channels_;
  std::vector<std::pair<std::size_t, std::size_t>> tap_index_;  // per tensor in order: level, index into the outputs
  std::vector<std::string> output_names_;
  mutable cv::dnn::Net net_;
  mutable std::mutex mutex_;
};

// One image (one augmentation) as the trainer sees it.
struct CachedImage {
  std::vector<std::vector<Eigen::half>> features;       // per level: cells x channels, cell-major
  std::vector<std::vector<head::CellTarget>> targets;  // per level: one per cell
  std::vector<head::TruthBox> truth;                   // input pixels (for validation AP)
  std::uint8_t labelled = 0;
  int positives = 0;
};

// Channels x count float block of cells [first, first + count) of one level.
void load_cells(const CachedImage& image, int level, int channels, int first, int count, Eigen::MatrixXf& out, int out_col);

}  // namespace startle::detector::train
