// The sound classifier interface the fear module uses: probabilities over the model's classes
// for one clip (any rate / channel count). Two back ends share the windowed log-mel front end:
// the built-in network (tensor archive) and user-supplied ONNX files run by OpenCV DNN.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "models/sound/sound_frontend.hpp"

namespace startle::sound {

class SoundClassifier {
 public:
  virtual ~SoundClassifier();
  // Only the classes the model has weights for (a subset of the paper's 14 for the shipped one).
  virtual const std::vector<std::string>& class_names() const = 0;
  // Probabilities over class_names(), summing to one. A clip shorter than the window is padded
  // with silence; a longer one is scored over evenly spaced windows whose probabilities are
  // averaged, weighted by each window's mean power. Throws std::invalid_argument on an empty clip.
  virtual std::vector<float> classify(const audio::AudioClip& clip) const = 0;
};

// Both back ends: the shared front end plus "window -> probabilities".
class WindowedClassifier : public SoundClassifier {
 public:
  WindowedClassifier(FrontendConfig frontend, std::vector<std::string> classes);
  const std::vector<std::string>& class_names() const override { return classes_; }
  std::vector<float> classify(const audio::AudioClip& clip) const override;
  // The same, from a precomputed log-mel dB spectrogram (training / evaluation reuse features).
  std::vector<float> classify_log_mel(const Eigen::MatrixXf& log_mel_db) const;
  // Probabilities for one normalised [n_mels][window_frames] window.
  virtual std::vector<float> window_probabilities(const std::vector<float>& window) const = 0;
  // Every window of a clip at once (the default scores them one by one; a back end that can run
  // them as one batch overrides it).
  virtual std::vector<std::vector<float>> batch_probabilities(const std::vector<FeatureWindow>& windows) const;
  const FrontendConfig& frontend() const { return frontend_; }

 private:
  FrontendConfig frontend_;
  std::vector<std::string> classes_;
};

// `model_file`: a built-in network (tensor archive, e.g. models/sound/default/sound_cnn.bin) or an
// ONNX sidecar (*.json, see onnx/onnx_sound_classifier.hpp). Throws models::ModelFileError or
// std::runtime_error with the reason on a bad file.
std::unique_ptr<SoundClassifier> load_sound_classifier(const std::filesystem::path& model_file);

// models/sound/default/sound_cnn.bin under startle_home().
std::filesystem::path default_sound_model_path();

}  // namespace startle::sound
