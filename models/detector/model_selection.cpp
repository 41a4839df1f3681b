#include "models/detector/model_selection.hpp"

#include <stdexcept>

namespace startle::detector {

DetectorSpec resolve_model_selection(const ModelSelection& s) {
  const bool sidecar = s.model.extension() == ".json";
  if (sidecar) {
    if (!s.format.empty() || !s.classes.empty() || s.size != 0 || !s.weights.empty())
      throw std::invalid_argument("--format/--classes/--size/--weights are for a bare model file, not a sidecar (" +
                                  s.model.string() + ")");
    return load_detector_spec(s.model);
  }
  if (s.format.empty()) throw std::invalid_argument("a bare model file needs --format yolov5|yolov8|darknet|nanodet|fastestdet");
  if (s.classes.empty()) throw std::invalid_argument("a bare model file needs --classes FILE (one name per line)");
  ModelFormat format;
  try {
    format = parse_model_format(s.format);
  } catch (const std::exception& e) {
    throw std::invalid_argument(e.what());
  }
  if (format == ModelFormat::darknet && s.weights.empty()) throw std::invalid_argument("--format darknet needs --weights FILE");
  if (format != ModelFormat::darknet && !s.weights.empty()) throw std::invalid_argument("--weights is only for --format darknet");
  return spec_for_model_file(s.model, format, s.classes, s.size, s.weights);
}

}  // namespace startle::detector
