#include "server/cli/detector_options.hpp"

#include <stdexcept>

#include "server/cli/command_registry.hpp"

namespace startle::cli {

void add_detector_model_options(CLI::App& app, DetectorModelOptions& o, const std::string& model_help, bool model_required) {
  auto* model = app.add_option("--model", o.model, model_help);
  if (model_required) model->required();
  app.add_option("--format", o.format, "yolov5|yolov8|darknet|nanodet|fastestdet (bare model file)");
  app.add_option("--classes", o.classes, "class names file (bare model file)");
  app.add_option("--size", o.size, "square input size (bare model file)");
  app.add_option("--weights", o.weights, "Darknet .weights (with --format darknet)");
}

detector::DetectorSpec resolve_detector_options(const DetectorModelOptions& o, const std::filesystem::path& default_model) {
  detector::ModelSelection sel;
  sel.model = o.model.empty() ? default_model : std::filesystem::path(o.model);
  if (sel.model.empty()) throw UsageError("--model is required");
  sel.format = o.format;
  sel.classes = o.classes;
  sel.size = o.size;
  sel.weights = o.weights;
  try {
    return detector::resolve_model_selection(sel);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

}  // namespace startle::cli
