#include "models/sound/sound_classifier.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/config/config_loader.hpp"
#include "models/sound/builtin_sound_classifier.hpp"
#include "models/sound/onnx/onnx_sound_classifier.hpp"

namespace startle::sound {

SoundClassifier::~SoundClassifier() = default;

WindowedClassifier::WindowedClassifier(FrontendConfig frontend, std::vector<std::string> classes)
    : frontend_(std::move(frontend)), classes_(std::move(classes)) {
  frontend_.validate();
  if (classes_.empty()) throw std::invalid_argument("sound classifier: no classes");
}

std::vector<float> WindowedClassifier::classify(const audio::AudioClip& clip) const {
  return classify_log_mel(clip_log_mel(clip, frontend_));
}

std::vector<std::vector<float>> WindowedClassifier::batch_probabilities(const std::vector<FeatureWindow>& windows) const {
  std::vector<std::vector<float>> probs;
  for (const auto& w : windows) probs.push_back(window_probabilities(w.values));
  return probs;
}

std::vector<float> WindowedClassifier::classify_log_mel(const Eigen::MatrixXf& log_mel_db) const {
  const auto windows = make_windows(log_mel_db, frontend_);
  std::vector<double> weights;
  for (const auto& w : windows) weights.push_back(w.weight);
  return pool_windows(batch_probabilities(windows), weights);
}

std::unique_ptr<SoundClassifier> load_sound_classifier(const std::filesystem::path& model_file) {
  if (!std::filesystem::is_regular_file(model_file)) throw std::runtime_error(model_file.string() + ": sound model file not found");
  std::string ext = model_file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".json") return load_onnx_sound_classifier(model_file);
  return load_builtin_sound_classifier(model_file);
}

std::filesystem::path default_sound_model_path() {
  return config::startle_home() / "models" / "sound" / "default" / "sound_cnn.bin";
}

}  // namespace startle::sound
