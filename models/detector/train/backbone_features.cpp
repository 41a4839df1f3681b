#include "models/detector/train/backbone_features.hpp"

#include <algorithm>

#include "models/common/file_bytes.hpp"
#include "models/common/onnx/graph_append.hpp"
#include "models/common/onnx/graph_builder.hpp"
#include "models/common/onnx/protobuf_reader.hpp"
#include "models/detector/detector.hpp"
#include "models/detector/preprocess.hpp"

namespace startle::detector::train {
namespace {

// OpenCV names layers after ONNX node names, not tensors, and computes only what the graph's
// outputs need: an Identity per feature tensor, declared a graph output, makes each an output of
// its own, found by its grid size after the forward pass.
std::string tap_name(std::size_t level, std::size_t k) { return "startle_feature_tap_" + std::to_string(level) + "_" + std::to_string(k); }

std::string tapped_backbone(const DetectorSpec& spec, const std::vector<head::LevelGrid>& grids) {
  std::string bytes;
  try {
    bytes = models::file_bytes(spec.model);
  } catch (const std::runtime_error& e) {
    throw DetectorError(std::string("the backbone: ") + e.what());
  }
  onnx::GraphBuilder taps("startle_feature_taps");
  for (std::size_t l = 0; l < spec.feature_tensors.size(); ++l)
    for (std::size_t k = 0; k < spec.feature_tensors[l].size(); ++k) {
      const std::string tap = tap_name(l, k);
      taps.node("Identity", {spec.feature_tensors[l][k]}, tap);
      taps.output(tap, {1, 1, grids[l].height, grids[l].width});  // channels unknown yet; OpenCV only reads the rank
    }
  try {
    return onnx::append_graph(bytes, onnx::model_bytes(taps, 11));
  } catch (const onnx::ProtoFormatError& e) {
    throw DetectorError("the backbone " + spec.model.string() + " is not an ONNX model: " + e.what());
  }
}

}  // namespace

BackboneFeatures::BackboneFeatures(const DetectorSpec& backbone) : spec_(backbone) {
  if (spec_.format != ModelFormat::nanodet) throw DetectorError("train detector: the backbone must be a nanodet model");
  if (spec_.feature_tensors.size() != spec_.strides.size())
    throw DetectorError("train detector: the backbone sidecar lists no 'nanodet.features' (one backbone tensor per stride)");
  if (!std::filesystem::is_regular_file(spec_.model)) throw DetectorError("backbone model not found: " + spec_.model.string());
  grids_ = head::level_grids({spec_.input_width, spec_.input_height}, spec_.strides);
  const std::string model = tapped_backbone(spec_, grids_);
  try {
    net_ = cv::dnn::readNetFromONNX(model.data(), model.size());
  } catch (const cv::Exception& e) {
    throw DetectorError("cannot load the backbone " + spec_.model.string() + " with its feature tensors " +
                        nlohmann::json(spec_.feature_tensors).dump() + " (names right?): " + e.what());
  }
  output_names_ = net_.getUnconnectedOutLayersNames();
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  const cv::Mat grey(spec_.input_height, spec_.input_width, CV_8UC3, cv::Scalar::all(114));
  for (std::size_t l = 0; l < grids_.size(); ++l)
    for (std::size_t k = 0; k < spec_.feature_tensors[l].size(); ++k) {
      const auto it = std::find(output_names_.begin(), output_names_.end(), tap_name(l, k));
      if (it == output_names_.end()) throw DetectorError("backbone: OpenCV gives no output for the tensor " + spec_.feature_tensors[l][k]);
      tap_index_.emplace_back(l, static_cast<std::size_t>(it - output_names_.begin()));
    }
  const auto maps = forward_maps(grey, &tensor_channels_);  // checks names and shapes once, and learns the channel counts
  for (const auto& m : maps) channels_.push_back(static_cast<int>(m.rows()));
}

std::vector<Eigen::MatrixXf> BackboneFeatures::run(const cv::Mat& input_bgr) const { return forward_maps(input_bgr, nullptr); }

std::vector<Eigen::MatrixXf> BackboneFeatures::forward_maps(const cv::Mat& input_bgr, std::vector<std::vector<int>>* channels_out) const {
  std::vector<cv::Mat> outs;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      net_.setInput(make_blob(input_bgr, spec_.rgb, spec_.mean, spec_.std));
      net_.forward(outs, output_names_);
    } catch (const cv::Exception& e) {
      throw DetectorError("backbone " + spec_.model.string() + ": cannot compute the feature tensors (names right?): " + e.what());
    }
  }
  std::vector<Eigen::MatrixXf> maps(grids_.size());
  std::vector<std::vector<int>> channels(grids_.size());
  std::vector<std::vector<const cv::Mat*>> parts(grids_.size());
  std::size_t t = 0;
  for (std::size_t l = 0; l < grids_.size(); ++l)
    for (std::size_t k = 0; k < spec_.feature_tensors[l].size(); ++k, ++t) {
      const cv::Mat& m = outs.at(tap_index_[t].second);
      const auto& g = grids_[l];
      if (m.dims != 4 || m.size[0] != 1 || m.size[2] != g.height || m.size[3] != g.width || m.type() != CV_32F)
        throw DetectorError("backbone tensor " + spec_.feature_tensors[l][k] + " is not 1xCx" + std::to_string(g.height) + "x" +
                            std::to_string(g.width) + " (it is " + std::to_string(m.dims) + "-D)");
      parts[l].push_back(&m);
      channels[l].push_back(m.size[1]);
    }
  for (std::size_t l = 0; l < grids_.size(); ++l) {
    int total = 0;
    for (int c : channels[l]) total += c;
    maps[l].resize(total, grids_[l].cells());
    int row = 0;
    for (std::size_t k = 0; k < parts[l].size(); ++k) {
      // OpenCV gives C x (H*W) row-major: each tensor fills its block of rows (channels).
      const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> chw(parts[l][k]->ptr<float>(), channels[l][k],
                                                                                                       grids_[l].cells());
      maps[l].middleRows(row, channels[l][k]) = chw;
      row += channels[l][k];
    }
  }
  if (channels_out) *channels_out = channels;
  return maps;
}

void load_cells(const CachedImage& image, int level, int channels, int first, int count, Eigen::MatrixXf& out, int out_col) {
  const auto& f = image.features[static_cast<std::size_t>(level)];
  for (int k = 0; k < count; ++k) {
    const Eigen::half* src = f.data() + static_cast<std::size_t>(first + k) * channels;
    float* dst = out.col(out_col + k).data();
    for (int c = 0; c < channels; ++c) dst[c] = static_cast<float>(src[c]);
  }
}

}  // namespace startle::detector::train
