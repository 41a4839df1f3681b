// The ONNX back end: any classifier exported to ONNX (e.g. a Keras EfficientNetV2B1 via tf2onnx,
// or startle's own network via onnx_export.hpp), run by OpenCV DNN. A JSON sidecar describes it:
//   {"format": "startle-sound-onnx/1", "onnx": "model.onnx", "classes": [...],
//    "frontend": {sample_rate, n_fft, win_length, hop, n_mels, fmin, fmax, top_db, window_frames,
//                 hop_frames, db_reference: window_max|absolute, floor_db, band_mean, band_std},
//    "input": {"layout": nchw|nhwc, "height", "width" (the window is resized to this),
//              "channels": 1|3 (replicated), "freq_axis": low_first|high_first, "scale", "offset"},
//    "output": probabilities|logits}
// Each input value is (front-end value) * scale + offset.
#pragma once
#include <filesystem>
#include <memory>
#include <mutex>
#include <opencv2/dnn.hpp>

#include "models/sound/sound_classifier.hpp"

namespace startle::sound {

struct OnnxInputSpec {
  std::string layout = "nchw";
  int height = 0, width = 0, channels = 1;
  bool high_freq_first = false;
  float scale = 1.0f, offset = 0.0f;
  bool output_logits = false;
};

class OnnxSoundClassifier : public WindowedClassifier {
 public:
  OnnxSoundClassifier(const std::filesystem::path& onnx_file, FrontendConfig frontend, std::vector<std::string> classes, OnnxInputSpec input);
  std::vector<float> window_probabilities(const std::vector<float>& window) const override;

 private:
  OnnxInputSpec input_;
  mutable cv::dnn::Net net_;  // forward() is not const in OpenCV
  mutable std::mutex mutex_;
};

// Throws std::runtime_error naming the sidecar on any problem (missing keys, bad ONNX, wrong
// output size).
std::unique_ptr<OnnxSoundClassifier> load_onnx_sound_classifier(const std::filesystem::path& sidecar_json);

}  // namespace startle::sound
