#include "models/sound/builtin_sound_classifier.hpp"

#include <set>
#include <stdexcept>

namespace startle::sound {

BuiltinSoundClassifier::BuiltinSoundClassifier(nn::CnnWeights weights, FrontendConfig frontend, std::vector<std::string> classes)
    : WindowedClassifier(std::move(frontend), std::move(classes)), model_(std::move(weights)) {
  const auto& a = model_.arch();
  if (a.n_mels != this->frontend().mel.n_mels || a.frames != this->frontend().window_frames)
    throw std::invalid_argument("sound model: network input " + std::to_string(a.n_mels) + "x" + std::to_string(a.frames) +
                                " differs from the front end's window");
  if (static_cast<std::size_t>(a.n_classes) != class_names().size())
    throw std::invalid_argument("sound model: " + std::to_string(a.n_classes) + " outputs but " + std::to_string(class_names().size()) + " class names");
}

std::vector<float> BuiltinSoundClassifier::window_probabilities(const std::vector<float>& window) const {
  if (window.size() != static_cast<std::size_t>(model_.arch().n_mels) * model_.arch().frames)
    throw std::invalid_argument("sound model: window has the wrong size");
  return nn::softmax(model_.logits(window.data()));
}

void save_builtin_sound_model(const std::filesystem::path& file, const nn::CnnWeights& weights, const FrontendConfig& frontend,
                              const std::vector<std::string>& classes, const nlohmann::json& extra) {
  models::TensorArchive archive;
  archive.metadata = extra;
  archive.metadata["format"] = "startle-sound-cnn/1";
  archive.metadata["classes"] = classes;
  archive.metadata["frontend"] = frontend_to_json(frontend);
  nn::put_cnn_weights(weights, archive);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  models::save_tensor_archive(archive, file);
}

std::unique_ptr<BuiltinSoundClassifier> load_builtin_sound_classifier(const std::filesystem::path& file) {
  const auto archive = models::load_tensor_archive(file);
  const auto& meta = archive.metadata;
  if (meta.value("format", std::string()) != "startle-sound-cnn/1")
    throw models::ModelFileError(file.string(), "not a startle sound model (metadata format is not startle-sound-cnn/1)");
  try {
    auto classes = meta.at("classes").get<std::vector<std::string>>();
    std::set<std::string> unique(classes.begin(), classes.end());
    if (unique.size() != classes.size()) throw std::invalid_argument("duplicate class names");
    return std::make_unique<BuiltinSoundClassifier>(nn::get_cnn_weights(archive, file.string()), frontend_from_json(meta.at("frontend")), classes);
  } catch (const models::ModelFileError&) {
    throw;
  } catch (const std::exception& e) {
    throw models::ModelFileError(file.string(), e.what());
  }
}

}  // namespace startle::sound
