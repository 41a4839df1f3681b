// `startle detect --model SIDECAR.json IMAGE... [--json]`: runs the detector on image files and
// prints their detections (boxes in original-image pixels [x, y, w, h]).
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "models/detector/model_selection.hpp"
#include "models/detector/opencv_detector.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct DetectOptions {
  startle::detector::ModelSelection model;
  std::string model_path, classes, weights;
  std::vector<std::string> images;
  double confidence = -1;
  bool json = false;
};

int run_detect(const DetectOptions& o) {
  using namespace startle;
  detector::ModelSelection sel = o.model;
  sel.model = o.model_path;
  sel.classes = o.classes;
  sel.weights = o.weights;
  detector::DetectorSpec spec;
  try {
    spec = detector::resolve_model_selection(sel);
  } catch (const std::invalid_argument& e) {
    throw cli::UsageError(e.what());
  }
  if (o.confidence >= 0) spec.confidence_threshold = static_cast<float>(o.confidence);
  const auto det = detector::make_detector(spec);
  nlohmann::json results = nlohmann::json::array();
  for (const auto& path : o.images) {
    const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
    if (image.empty()) throw std::runtime_error("cannot read image " + path);
    nlohmann::json dets = nlohmann::json::array();
    for (const auto& d : det->detect(image))
      dets.push_back({{"class", d.label}, {"confidence", d.confidence}, {"box", {d.box.x, d.box.y, d.box.width, d.box.height}}});
    results.push_back({{"image", path}, {"detections", dets}});
  }
  cli::print_result({{"results", results}}, o.json);
  return 0;
}

const startle::cli::CommandRegistration registration{
    {"", "detect", "Detect objects in images with a detector model",
     [](CLI::App& app) {
       auto o = std::make_shared<DetectOptions>();
       app.add_option("--model", o->model_path, "detector sidecar .json, or a bare .onnx/.cfg with --format")->required();
       app.add_option("images", o->images, "image files")->required();
       app.add_option("--format", o->model.format, "yolov5|yolov8|darknet|nanodet|fastestdet (bare model file)");
       app.add_option("--classes", o->classes, "class names file (bare model file)");
       app.add_option("--size", o->model.size, "square input size (bare model file)");
       app.add_option("--weights", o->weights, "Darknet .weights (with --format darknet)");
       app.add_option("--conf", o->confidence, "confidence threshold (default: the model's)")->check(CLI::Range(0.0, 1.0));
       startle::cli::add_json_flag(app, o->json);
       return [o] { return run_detect(*o); };
     }}};

}  // namespace
