// Exports the built-in network (folded weights) to an ONNX file plus the JSON sidecar that
// describes its front end, so the same model also runs through the ONNX back end.
#pragma once
#include <filesystem>

#include "models/sound/builtin_sound_classifier.hpp"

namespace startle::sound::onnx {

// Writes <stem>.onnx next to `sidecar_json` and the sidecar itself. Input "logmel"
// [1, 1, n_mels, window_frames], output "probabilities" [1, n_classes] (opset 13).
void export_onnx(const BuiltinSoundClassifier& model, const std::filesystem::path& sidecar_json);

// The ONNX bytes alone (for tests).
std::string onnx_model_bytes(const nn::CnnWeights& weights);

}  // namespace startle::sound::onnx
