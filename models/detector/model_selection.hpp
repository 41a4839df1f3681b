// How the detector commands name a model: a JSON sidecar, or a bare ONNX/Darknet file plus
// --format, --classes, --size, --weights. Bad combinations are std::invalid_argument (usage).
#pragma once
#include <filesystem>
#include <string>

#include "models/detector/detector_spec.hpp"

namespace startle::detector {

struct ModelSelection {
  std::filesystem::path model;  // sidecar .json or model file
  std::string format;           // empty with a sidecar
  std::filesystem::path classes;
  int size = 0;
  std::filesystem::path weights;
};

DetectorSpec resolve_model_selection(const ModelSelection& selection);

}  // namespace startle::detector
