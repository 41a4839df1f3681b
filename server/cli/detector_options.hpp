// The model-choosing options that `detect`, `eval detector` and `bench detector` share: a JSON
// sidecar, or a bare ONNX/Darknet file described by --format/--classes/--size/--weights.
#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "models/detector/detector_spec.hpp"
#include "models/detector/model_selection.hpp"

namespace startle::cli {

struct DetectorModelOptions {
  std::string model;  // sidecar .json or bare model file; empty = the default sidecar (if allowed)
  std::string format, classes, weights;
  int size = 0;
};

// Adds --model (required unless the command has a default) and the bare-file options.
void add_detector_model_options(CLI::App& app, DetectorModelOptions& o, const std::string& model_help, bool model_required);

// The detector the options name; a bad combination is a UsageError (exit 2). An empty --model
// means `default_model` (which must then be non-empty).
detector::DetectorSpec resolve_detector_options(const DetectorModelOptions& o,
                                                const std::filesystem::path& default_model = {});

}  // namespace startle::cli
