// The built-in back end: the forward-only CNN (nn/cnn_model.hpp) behind the windowed front end,
// stored as one tensor archive (weights + metadata: classes, front end, arch, training record).
#pragma once
#include <filesystem>
#include <memory>

#include "models/sound/nn/cnn_model.hpp"
#include "models/sound/sound_classifier.hpp"

namespace startle::sound {

class BuiltinSoundClassifier : public WindowedClassifier {
 public:
  BuiltinSoundClassifier(nn::CnnWeights weights, FrontendConfig frontend, std::vector<std::string> classes);
  std::vector<float> window_probabilities(const std::vector<float>& window) const override;
  const nn::CnnModel& model() const { return model_; }

 private:
  nn::CnnModel model_;
};

// `extra` metadata (training record, scores) is stored alongside.
void save_builtin_sound_model(const std::filesystem::path& file, const nn::CnnWeights& weights, const FrontendConfig& frontend,
                              const std::vector<std::string>& classes, const nlohmann::json& extra = nlohmann::json::object());
std::unique_ptr<BuiltinSoundClassifier> load_builtin_sound_classifier(const std::filesystem::path& file);

}  // namespace startle::sound
