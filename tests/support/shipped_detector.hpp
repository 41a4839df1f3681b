// The file a fixture needs for the configured detector: the ONNX model its sidecar names (for the
// shipped default, NanoDet's converted model under models/detector/nanodet/, made by setup), so a
// test skips with that path when setup has not made it.
#pragma once
#include <filesystem>

#include "models/detector/detector_spec.hpp"

namespace startle::test {

// `sidecar`: the config's detector.model.
inline std::filesystem::path detector_model_file(const std::filesystem::path& sidecar) {
  if (!std::filesystem::exists(sidecar)) return sidecar;
  return detector::load_detector_spec(sidecar).model;
}

}  // namespace startle::test
