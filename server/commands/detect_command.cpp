// `startle detect --model SIDECAR.json IMAGE... [--json]`: runs the detector on image files and
// prints their detections (boxes in original-image pixels [x, y, w, h]).
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "models/detector/opencv_detector.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/detector_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct DetectOptions {
  startle::cli::DetectorModelOptions model;
  std::vector<std::string> images;
  double confidence = -1;
  bool json = false;
};

int run_detect(const DetectOptions& o) {
  using namespace startle;
  auto spec = cli::resolve_detector_options(o.model);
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
       startle::cli::add_detector_model_options(app, o->model, "detector sidecar .json, or a bare .onnx/.cfg with --format", true);
       app.add_option("images", o->images, "image files")->required();
       app.add_option("--conf", o->confidence, "confidence threshold (default: the model's)")->check(CLI::Range(0.0, 1.0));
       startle::cli::add_json_flag(app, o->json);
       return [o] { return run_detect(*o); };
     }}};

}  // namespace
