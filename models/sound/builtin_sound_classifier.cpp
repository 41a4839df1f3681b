#include "models/sound/builtin_sound_classifier.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "models/sound/onnx/onnx_export.hpp"

namespace startle::sound {

BuiltinSoundClassifier::BuiltinSoundClassifier(nn::CnnWeights weights, FrontendConfig frontend, std::vector<std::string> classes)
    : WindowedClassifier(std::move(frontend), std::move(classes)), model_(std::move(weights)) {
  const auto& a = model_.arch();
  if (a.n_mels != this->frontend().mel.n_mels || a.frames != this->frontend().window_frames)
    throw std::invalid_argument("sound model: network input " + std::to_string(a.n_mels) + "x" + std::to_string(a.frames) +
                                " differs from the front end's window");
  if (static_cast<std::size_t>(a.n_classes) != class_names().size())
    throw std::invalid_argument("sound model: " + std::to_string(a.n_classes) + " outputs but " + std::to_string(class_names().size()) + " class names");
  const std::string bytes = onnx::onnx_model_bytes(model_.weights());
  try {
    net_ = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
  } catch (const cv::Exception& e) {
    throw std::runtime_error(std::string("sound model: OpenCV DNN cannot build the network: ") + e.what());
  }
  if (net_.empty()) throw std::runtime_error("sound model: OpenCV DNN built an empty network");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
}

std::vector<float> BuiltinSoundClassifier::window_probabilities(const std::vector<float>& window) const {
  return batch_probabilities({FeatureWindow{window, 1.0}}).front();
}

std::vector<std::vector<float>> BuiltinSoundClassifier::batch_probabilities(const std::vector<FeatureWindow>& windows) const {
  const auto& a = model_.arch();
  const std::size_t size = static_cast<std::size_t>(a.n_mels) * a.frames;
  if (windows.empty()) return {};
  const int dims[4] = {static_cast<int>(windows.size()), 1, a.n_mels, a.frames};
  cv::Mat blob(4, dims, CV_32F);
  for (std::size_t i = 0; i < windows.size(); ++i) {
    if (windows[i].values.size() != size) throw std::invalid_argument("sound model: window has the wrong size");
    std::copy(windows[i].values.begin(), windows[i].values.end(), blob.ptr<float>() + i * size);
  }
  cv::Mat out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    net_.setInput(blob);
    out = net_.forward().clone();
  }
  if (out.total() != windows.size() * static_cast<std::size_t>(a.n_classes))
    throw std::runtime_error("sound model: OpenCV DNN returned the wrong number of outputs");
  std::vector<std::vector<float>> probs;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const float* row = out.ptr<float>() + i * static_cast<std::size_t>(a.n_classes);
    probs.emplace_back(row, row + a.n_classes);
  }
  return probs;
}

std::vector<float> BuiltinSoundClassifier::reference_window_probabilities(const std::vector<float>& window) const {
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
