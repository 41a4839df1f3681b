#include "models/sound/onnx/onnx_sound_classifier.hpp"

#include <fstream>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "models/sound/class_names.hpp"
#include "models/sound/nn/cnn_model.hpp"

namespace startle::sound {

OnnxSoundClassifier::OnnxSoundClassifier(const std::filesystem::path& onnx_file, FrontendConfig frontend, std::vector<std::string> classes,
                                         OnnxInputSpec input)
    : WindowedClassifier(std::move(frontend), std::move(classes)), input_(input) {
  if (input_.layout != "nchw" && input_.layout != "nhwc") throw std::invalid_argument("input.layout must be nchw or nhwc");
  if (input_.height < 1 || input_.height > 4096 || input_.width < 1 || input_.width > 4096) throw std::invalid_argument("input height/width must be in 1..4096");
  if (input_.channels != 1 && input_.channels != 3) throw std::invalid_argument("input.channels must be 1 or 3");
  try {
    net_ = cv::dnn::readNetFromONNX(onnx_file.string());
  } catch (const cv::Exception& e) {
    throw std::runtime_error(onnx_file.string() + ": OpenCV cannot read this ONNX file: " + e.what());
  }
  if (net_.empty()) throw std::runtime_error(onnx_file.string() + ": OpenCV read an empty network");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // One trial run so a model whose output does not match the class list fails at load time.
  const auto probe = window_probabilities(std::vector<float>(static_cast<std::size_t>(this->frontend().mel.n_mels) * this->frontend().window_frames, 0.0f));
  (void)probe;
}

std::vector<float> OnnxSoundClassifier::window_probabilities(const std::vector<float>& window) const {
  const int m = frontend().mel.n_mels, w = frontend().window_frames;
  if (window.size() != static_cast<std::size_t>(m) * w) throw std::invalid_argument("onnx sound model: window has the wrong size");
  cv::Mat img(m, w, CV_32F, const_cast<float*>(window.data()));
  cv::Mat work = img.clone();
  if (input_.high_freq_first) cv::flip(work, work, 0);
  if (work.rows != input_.height || work.cols != input_.width) cv::resize(work, work, cv::Size(input_.width, input_.height), 0, 0, cv::INTER_LINEAR);
  work = work * input_.scale + input_.offset;
  const int h = input_.height, wd = input_.width, c = input_.channels;
  cv::Mat blob;
  if (input_.layout == "nchw") {
    const int dims[4] = {1, c, h, wd};
    blob.create(4, dims, CV_32F);
    for (int ch = 0; ch < c; ++ch) work.copyTo(cv::Mat(h, wd, CV_32F, blob.ptr<float>() + static_cast<std::size_t>(ch) * h * wd));
  } else {
    const int dims[4] = {1, h, wd, c};
    blob.create(4, dims, CV_32F);
    float* dst = blob.ptr<float>();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < wd; ++x)
        for (int ch = 0; ch < c; ++ch) *dst++ = work.at<float>(y, x);
  }
  cv::Mat out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    net_.setInput(blob);
    out = net_.forward().clone();
  }
  if (out.total() != class_names().size())
    throw std::runtime_error("onnx sound model: output has " + std::to_string(out.total()) + " values but the sidecar lists " +
                             std::to_string(class_names().size()) + " classes");
  std::vector<float> v(out.ptr<float>(), out.ptr<float>() + out.total());
  if (input_.output_logits) return nn::softmax(v);
  double sum = 0;
  for (float p : v) sum += p;
  if (!(sum > 0)) throw std::runtime_error("onnx sound model: output is not a probability vector (set \"output\": \"logits\"?)");
  for (auto& p : v) p = static_cast<float>(p / sum);
  return v;
}

std::unique_ptr<OnnxSoundClassifier> load_onnx_sound_classifier(const std::filesystem::path& sidecar) {
  auto fail = [&](const std::string& why) { return std::runtime_error(sidecar.string() + ": " + why); };
  std::ifstream in(sidecar);
  if (!in) throw fail("cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("not valid JSON: ") + e.what());
  }
  try {
    if (j.value("format", std::string()) != "startle-sound-onnx/1") throw fail("\"format\" must be \"startle-sound-onnx/1\"");
    auto onnx_file = std::filesystem::path(j.at("onnx").get<std::string>());
    if (onnx_file.is_relative()) onnx_file = sidecar.parent_path() / onnx_file;
    if (!std::filesystem::is_regular_file(onnx_file)) throw fail("ONNX file not found: " + onnx_file.string());
    std::vector<std::string> classes;
    for (const auto& name : j.at("classes").get<std::vector<std::string>>()) classes.push_back(to_paper_class(name).value_or(name));
    if (std::set<std::string>(classes.begin(), classes.end()).size() != classes.size()) throw fail("duplicate class names");
    auto frontend = frontend_from_json(j.at("frontend"));
    const auto& ji = j.at("input");
    OnnxInputSpec spec;
    spec.layout = ji.value("layout", spec.layout);
    spec.height = ji.value("height", frontend.mel.n_mels);
    spec.width = ji.value("width", frontend.window_frames);
    spec.channels = ji.value("channels", 1);
    const std::string axis = ji.value("freq_axis", std::string("low_first"));
    if (axis != "low_first" && axis != "high_first") throw fail("input.freq_axis must be low_first or high_first");
    spec.high_freq_first = axis == "high_first";
    spec.scale = ji.value("scale", 1.0f);
    spec.offset = ji.value("offset", 0.0f);
    const std::string output = j.value("output", std::string("probabilities"));
    if (output != "probabilities" && output != "logits") throw fail("\"output\" must be probabilities or logits");
    spec.output_logits = output == "logits";
    return std::make_unique<OnnxSoundClassifier>(onnx_file, std::move(frontend), std::move(classes), spec);
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("bad sidecar: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw fail(e.what());
  }
}

}  // namespace startle::sound
