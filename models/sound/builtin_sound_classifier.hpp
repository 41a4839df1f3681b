// The built-in back end: the forward-only CNN (nn/cnn_model.hpp) behind the windowed front end,
// stored as one tensor archive (weights + metadata: classes, front end, arch, training record).
// Windows are scored by OpenCV DNN on the network's own ONNX export, built in memory at load
// (its convolutions are 2-3x faster than the Eigen im2col forward on one core, which keeps a
// 5 s clip within the 5 ms budget); the Eigen forward stays as the independent reference the
// tests compare it with.
#pragma once
#include <filesystem>
#include <memory>
#include <mutex>
#include <opencv2/dnn.hpp>

#include "models/sound/nn/cnn_model.hpp"
#include "models/sound/sound_classifier.hpp"

namespace startle::sound {

class BuiltinSoundClassifier : public WindowedClassifier {
 public:
  BuiltinSoundClassifier(nn::CnnWeights weights, FrontendConfig frontend, std::vector<std::string> classes);
  std::vector<float> window_probabilities(const std::vector<float>& window) const override;
  std::vector<std::vector<float>> batch_probabilities(const std::vector<FeatureWindow>& windows) const override;
  // The same window through the Eigen forward (nn::CnnModel), for cross-checks.
  std::vector<float> reference_window_probabilities(const std::vector<float>& window) const;
  const nn::CnnModel& model() const { return model_; }

 private:
  nn::CnnModel model_;
  mutable cv::dnn::Net net_;  // forward() is not const in OpenCV
  mutable std::mutex mutex_;
};

// `extra` metadata (training record, scores) is stored alongside.
void save_builtin_sound_model(const std::filesystem::path& file, const nn::CnnWeights& weights, const FrontendConfig& frontend,
                              const std::vector<std::string>& classes, const nlohmann::json& extra = nlohmann::json::object());
std::unique_ptr<BuiltinSoundClassifier> load_builtin_sound_classifier(const std::filesystem::path& file);

}  // namespace startle::sound
