#include "models/detector/opencv_detector.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "core/config/config_loader.hpp"
#include "models/common/file_bytes.hpp"
#include "models/common/onnx/graph_append.hpp"
#include "models/detector/decode.hpp"
#include "models/detector/nms.hpp"
#include "models/detector/preprocess.hpp"

namespace startle::detector {

Detector::~Detector() = default;

namespace {

// The backbone with startle's trained head appended: one forward pass gives both heads' outputs.
cv::dnn::Net read_with_extra_head(const DetectorSpec& spec) {
  if (!std::filesystem::is_regular_file(spec.extra_head)) throw DetectorError("extra head not found: " + spec.extra_head.string());
  std::string merged;
  try {
    merged = onnx::append_graph(models::file_bytes(spec.model), models::file_bytes(spec.extra_head));
  } catch (const std::runtime_error& e) {  // unreadable file or not a protocol buffer
    throw DetectorError("cannot append the head " + spec.extra_head.string() + " to " + spec.model.string() + ": " + e.what());
  }
  try {
    return cv::dnn::readNetFromONNX(merged.data(), merged.size());
  } catch (const cv::Exception& e) {
    throw DetectorError("the head " + spec.extra_head.string() + " does not fit the model " + spec.model.string() +
                        " (does it read tensors this model has?): " + e.what());
  }
}

cv::dnn::Net read_net(const DetectorSpec& spec) {
  auto require = [](const std::filesystem::path& p, const std::string& what) {
    if (!std::filesystem::is_regular_file(p)) throw DetectorError(what + " not found: " + p.string());
  };
  require(spec.model, "model file");
  try {
    if (spec.format == ModelFormat::darknet) {
      require(spec.weights, "Darknet weights");
      return cv::dnn::readNetFromDarknet(spec.model.string(), spec.weights.string());
    }
    if (!spec.extra_head.empty()) return read_with_extra_head(spec);
    return cv::dnn::readNetFromONNX(spec.model.string());
  } catch (const cv::Exception& e) {
    throw DetectorError("cannot load " + to_string(spec.format) + " model " + spec.model.string() +
                        " (corrupt file or wrong format?): " + e.what());
  }
}

}  // namespace

OpenCvDetector::OpenCvDetector(DetectorSpec spec) : spec_(std::move(spec)) {
  if (spec_.class_names.empty()) throw DetectorError("detector " + spec_.model.string() + ": no class names");
  net_ = read_net(spec_);
  if (net_.empty()) throw DetectorError("cannot load model " + spec_.model.string() + ": OpenCV returned an empty net");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  output_names_ = net_.getUnconnectedOutLayersNames();
  cv::Mat grey(spec_.input_height, spec_.input_width, CV_8UC3, cv::Scalar::all(114));
  decode_outputs(spec_, forward(make_blob(grey, spec_.rgb, spec_.mean, spec_.std)), 2.f);  // shape check only
}

std::vector<cv::Mat> OpenCvDetector::forward(const cv::Mat& blob) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<cv::Mat> outs;
  try {
    net_.setInput(blob);
    net_.forward(outs, output_names_);
  } catch (const cv::Exception& e) {
    throw DetectorError("forward pass of " + spec_.model.string() + " failed (input 1x3x" +
                        std::to_string(spec_.input_height) + "x" + std::to_string(spec_.input_width) +
                        " wrong for this model?): " + e.what());
  }
  for (auto& m : outs) m = m.clone();  // the net reuses its buffers on the next call
  return outs;
}

std::vector<std::pair<std::string, cv::Mat>> OpenCvDetector::forward_raw(const cv::Mat& blob) const {
  auto outs = forward(blob);
  std::vector<std::pair<std::string, cv::Mat>> named;
  for (std::size_t i = 0; i < outs.size(); ++i) named.emplace_back(output_names_.at(i), outs[i]);
  return named;
}

std::vector<Detection> OpenCvDetector::detect(const cv::Mat& image) const {
  if (image.empty()) throw DetectorError("detect: empty image");
  cv::Mat bgr;
  if (image.type() == CV_8UC3) bgr = image;
  else if (image.type() == CV_8UC1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else if (image.type() == CV_8UC4) cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  else throw DetectorError("detect: expected an 8-bit BGR, grey or BGRA image");

  InputTransform transform;
  const cv::Size size(spec_.input_width, spec_.input_height);
  const cv::Mat input = spec_.resize == ResizeMode::letterbox
                            ? letterbox(bgr, size, spec_.pad_value, spec_.centre_padding, transform)
                            : stretch(bgr, size, transform);
  auto candidates = decode_outputs(spec_, forward(make_blob(input, spec_.rgb, spec_.mean, spec_.std)),
                                   spec_.confidence_threshold);
  auto kept = classwise_nms(candidates, spec_.nms_iou, spec_.max_detections);
  if (spec_.cross_class_iou > 0) kept = suppress_cross_class(candidates, kept, spec_.cross_class_iou);
  if (spec_.extra_classes > 0 && spec_.extra_yield_iou > 0)
    kept = yield_to_base_classes(candidates, kept, spec_.base_classes(), spec_.extra_yield_iou);

  const cv::Rect2f frame(0, 0, static_cast<float>(bgr.cols), static_cast<float>(bgr.rows));
  std::vector<Detection> out;
  for (int k : kept) {
    const auto& c = candidates[k];
    const cv::Rect2f box = transform.to_original(c.box) & frame;
    if (box.width <= 0 || box.height <= 0) continue;
    Detection d;
    d.class_id = c.class_id;
    d.label = spec_.class_names.at(static_cast<std::size_t>(c.class_id));
    const auto it = spec_.class_map.find(d.label);
    d.object = it == spec_.class_map.end() ? "" : it->second;
    d.confidence = c.score;
    d.box = box;
    out.push_back(std::move(d));
  }
  return out;
}

std::unique_ptr<OpenCvDetector> make_detector(const DetectorSpec& spec) { return std::make_unique<OpenCvDetector>(spec); }

std::unique_ptr<Detector> load_detector(const std::filesystem::path& sidecar_json) {
  return make_detector(load_detector_spec(sidecar_json));
}

std::filesystem::path default_detector_sidecar() {
  return config::startle_home() / "models" / "detector" / "nanodet_doorwin" / "nanodet_doorwin.json";
}

std::filesystem::path nanodet_backbone_sidecar() {
  return config::startle_home() / "models" / "detector" / "nanodet" / "nanodet.json";
}

}  // namespace startle::detector
