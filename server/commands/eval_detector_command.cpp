// `startle eval detector --model SIDECAR.json --images DIR --labels DIR [--metadata CSV] [--json]`:
// COCO-style mAP50 and mAP50-95 of a detector on a YOLO-labelled image folder, per class and
// overall, plus median ms per image. With --metadata a class is scored only on the images whose
// `labelled_classes` name it (datasets whose sources label some classes only).
#include <spdlog/spdlog.h>

#include <chrono>
#include <algorithm>
#include <memory>
#include <set>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "models/detector/detection_eval.hpp"
#include "models/detector/labelled_classes.hpp"
#include "models/detector/opencv_detector.hpp"
#include "models/detector/yolo_labels.hpp"
#include "core/util/logging.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/detector_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct EvalOptions {
  startle::cli::DetectorModelOptions model;
  std::string images, labels, label_classes, metadata;
  double confidence = 0.001;  // COCO evaluates nearly every box
  bool json = false;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

int run_eval(const EvalOptions& o) {
  using namespace startle;
  setup_logging("info", "");  // logs to stderr: stdout ends with the result
  namespace fs = std::filesystem;
  auto spec = cli::resolve_detector_options(o.model);
  spec.confidence_threshold = static_cast<float>(o.confidence);
  spec.cross_class_iou = 0;

  std::vector<std::string> truth_names;
  fs::path names_file = o.label_classes;
  if (names_file.empty()) {
    for (const auto& candidate : {fs::path(o.labels) / "classes.txt", fs::path(o.labels).parent_path() / "classes.txt"})
      if (fs::is_regular_file(candidate)) {
        names_file = candidate;
        break;
      }
  }
  truth_names = names_file.empty() ? spec.class_names : detector::read_class_names(names_file);
  const std::set<std::string> truth_set(truth_names.begin(), truth_names.end());

  const auto images = detector::list_images(o.images);
  if (images.empty()) throw std::runtime_error("no images in " + o.images);
  // Per image, the classes it labels (all of them without --metadata).
  std::vector<std::set<std::string>> labelled(images.size(), truth_set);
  if (!o.metadata.empty()) {
    const auto meta = detector::read_labelled_classes(o.metadata, truth_names);
    for (std::size_t i = 0; i < images.size(); ++i) labelled[i] = meta.of(images[i]);
  }
  const auto det = detector::make_detector(spec);
  std::vector<detector::LabelledBox> truth, found;
  std::vector<double> ms;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const cv::Mat image = cv::imread(images[i].string(), cv::IMREAD_COLOR);
    if (image.empty()) throw std::runtime_error("cannot read image " + images[i].string());
    const int id = static_cast<int>(i);
    for (const auto& l : detector::read_yolo_labels(fs::path(o.labels) / (images[i].stem().string() + ".txt"), image.size(),
                                                    static_cast<int>(truth_names.size())))
      truth.push_back({id, truth_names[static_cast<std::size_t>(l.class_id)], l.box, 1});
    const auto t0 = std::chrono::steady_clock::now();
    const auto dets = det->detect(image);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    for (const auto& d : dets) {
      // A model class counts for a labelled class of the same name, or of its mapped scene object.
      const std::string& name = truth_set.count(d.label) ? d.label : d.object;
      if (truth_set.count(name)) found.push_back({id, name, d.box, d.confidence});
    }
  }
  const auto m = detector::evaluate_detections(
      truth, found, [&](int image, const std::string& cls) { return labelled[static_cast<std::size_t>(image)].count(cls) > 0; },
      static_cast<int>(images.size()));
  nlohmann::json per_class = nlohmann::json::object();
  for (const auto& [cls, c] : m.per_class) {
    spdlog::info("AP50 {}: {:.4f} ({} boxes on {} images)", cls, c.ap50, c.n, c.images);
    per_class[cls] = {{"ap50", c.ap50}, {"ap50_95", c.ap50_95}, {"n", c.n}, {"images", c.images}};
  }
  spdlog::info("{} images, {} labelled boxes, {} detections kept for {} classes", images.size(), truth.size(), found.size(), m.classes);
  cli::print_result({{"map50", m.map50}, {"map50_95", m.map50_95}, {"per_class", per_class}, {"images", images.size()},
                     {"ms_per_image_median", median(ms)}},
                    o.json);
  return 0;
}

const startle::cli::CommandRegistration registration{
    {"eval", "detector", "COCO-style mAP50 / mAP50-95 of a detector on YOLO-labelled images",
     [](CLI::App& app) {
       auto o = std::make_shared<EvalOptions>();
       startle::cli::add_detector_model_options(app, o->model, "detector sidecar .json, or a bare .onnx/.cfg with --format", true);
       app.add_option("--images", o->images, "folder of images")->required();
       app.add_option("--labels", o->labels, "folder of YOLO label files <image stem>.txt")->required();
       app.add_option("--label-classes", o->label_classes, "class names of the label ids (default: classes.txt beside/above --labels, else the model's)");
       app.add_option("--metadata", o->metadata, "metadata.csv with 'file' and 'labelled_classes' (e.g. door+window): score a class only on images that label it")
           ->check(CLI::ExistingFile);
       app.add_option("--conf", o->confidence, "confidence threshold for the ranked detections (default 0.001)")->check(CLI::Range(0.0, 1.0));
       startle::cli::add_json_flag(app, o->json);
       return [o] { return run_eval(*o); };
     }}};

}  // namespace
