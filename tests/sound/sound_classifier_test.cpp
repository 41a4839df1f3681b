// The classifier interface end to end: a tiny network trained on generated clips, saved and
// loaded back, exported to ONNX (startle's own writer) and run by OpenCV DNN — the two back ends
// must agree to 1e-4, and the built-in classifier's OpenCV path must agree with its Eigen
// reference forward to 1e-4 — and bad model files rejected with clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "models/sound/builtin_sound_classifier.hpp"
#include "models/sound/class_names.hpp"
#include "models/sound/onnx/onnx_export.hpp"
#include "models/sound/onnx/onnx_sound_classifier.hpp"
#include "models/sound/train/sound_trainer.hpp"
#include "models/sound/train/train_network.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::sound;
namespace fs = std::filesystem;

namespace {

FrontendConfig small_frontend() {
  FrontendConfig f;
  f.mel.n_mels = 16;
  f.mel.fmax = 8000;
  f.window_frames = 24;
  f.hop_frames = 12;
  return f;
}

nn::CnnArch small_arch(int classes) {
  nn::CnnArch a;
  a.n_mels = 16;
  a.frames = 24;
  a.channels = {4, 6, 8};
  a.dense_units = 8;
  a.n_classes = classes;
  return a;
}

startle::audio::AudioClip make_clip(int kind, std::uint32_t seed, double seconds = 0.6, int rate = 16000, int channels = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd;
  startle::audio::AudioClip c;
  c.sample_rate = rate;
  c.channels.assign(channels, std::vector<float>(static_cast<std::size_t>(seconds * rate)));
  const double hz = 400 + 50 * (seed % 5);
  for (auto& ch : c.channels)
    for (std::size_t i = 0; i < ch.size(); ++i)
      ch[i] = kind == 0 ? 0.4f * static_cast<float>(std::sin(2 * M_PI * hz * i / rate)) + 0.01f * nd(rng) : 0.2f * nd(rng);
  return c;
}

std::unique_ptr<BuiltinSoundClassifier> random_model(int classes, std::uint64_t seed) {
  train::TrainNetwork<float> net(small_arch(classes), 0.0, seed);
  auto f = small_frontend();
  std::vector<std::string> names(paper_class_names().begin(), paper_class_names().begin() + classes);
  return std::make_unique<BuiltinSoundClassifier>(net.to_inference(), f, names);
}

void expect_close(const std::vector<float>& a, const std::vector<float>& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], tol) << "class " << i;
}

// Every window of the clip: OpenCV DNN (what classify() uses) against the Eigen reference forward.
void expect_opencv_matches_eigen(const BuiltinSoundClassifier& model, const startle::audio::AudioClip& clip) {
  const auto windows = make_windows(clip_log_mel(clip, model.frontend()), model.frontend());
  ASSERT_FALSE(windows.empty());
  for (const auto& w : windows) expect_close(model.window_probabilities(w.values), model.reference_window_probabilities(w.values), 1e-4f);
}

}  // namespace

TEST(SoundClassifier, TinyTrainingLearnsToneVersusNoise) {
  auto f = small_frontend();
  std::vector<train::FeatureClip> clips;
  for (int i = 0; i < 24; ++i) {
    train::FeatureClip c;
    c.label = i % 2;
    c.group = "rec" + std::to_string(i);
    c.source = "generated";
    c.file = c.group;
    c.log_mel_db = clip_log_mel(make_clip(c.label, static_cast<std::uint32_t>(i)), f);
    clips.push_back(std::move(c));
  }
  train::TrainOptions o;
  o.frontend = f;
  o.arch = small_arch(2);
  o.max_epochs = 12;
  o.batch_size = 8;
  o.samples_per_epoch = 48;
  o.val_fraction = 0.25;
  o.patience = 12;
  o.augment.reverb_probability = 0;
  const std::vector<std::string> classes{"siren", "clapping"};
  const auto result = train::train_sound_network(clips, {}, classes, o);
  EXPECT_EQ(result.history.size(), 12u);
  EXPECT_EQ(result.train_clips + result.val_clips, 24);
  EXPECT_GT(result.val_clips, 0);
  BuiltinSoundClassifier model(result.weights, result.frontend, classes);
  int correct = 0;
  for (int i = 100; i < 110; ++i) {
    const auto p = model.classify(make_clip(i % 2, static_cast<std::uint32_t>(i)));
    correct += (p[1] > p[0]) == (i % 2 == 1);
  }
  EXPECT_GE(correct, 9);
  // Same seed, same weights.
  const auto again = train::train_sound_network(clips, {}, classes, o);
  EXPECT_EQ(again.weights.dense2_w, result.weights.dense2_w);
}

TEST(SoundClassifier, SaveLoadAndAnyRateOrChannelCount) {
  const auto dir = startle::test::scratch_dir("sound-save");
  auto model = random_model(3, 5);
  save_builtin_sound_model(dir / "m.bin", model->model().weights(), model->frontend(), model->class_names());
  auto loaded = load_sound_classifier(dir / "m.bin");
  EXPECT_EQ(loaded->class_names(), model->class_names());
  const auto clip = make_clip(0, 1, 1.3);
  const auto p = loaded->classify(clip);
  expect_close(p, model->classify(clip), 1e-6f);
  double sum = 0;
  for (float v : p) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-5);
  // Stereo at 48 kHz is mono-mixed and resampled inside; a short clip is padded.
  EXPECT_EQ(loaded->classify(make_clip(0, 1, 1.3, 48000, 2)).size(), 3u);
  EXPECT_EQ(loaded->classify(make_clip(1, 2, 0.05)).size(), 3u);
  EXPECT_THROW(loaded->classify(startle::audio::AudioClip{}), std::invalid_argument);
}

TEST(SoundClassifier, BadModelFilesAreClearErrors) {
  const auto dir = startle::test::scratch_dir("sound-bad");
  EXPECT_THROW(load_sound_classifier(dir / "missing.bin"), std::runtime_error);
  std::ofstream(dir / "junk.bin", std::ios::binary) << "not a model at all";
  EXPECT_THROW(load_sound_classifier(dir / "junk.bin"), startle::models::ModelFileError);
  auto model = random_model(2, 6);
  save_builtin_sound_model(dir / "m.bin", model->model().weights(), model->frontend(), model->class_names());
  const auto size = fs::file_size(dir / "m.bin");
  fs::resize_file(dir / "m.bin", size / 2);
  EXPECT_THROW(load_sound_classifier(dir / "m.bin"), startle::models::ModelFileError);
  std::ofstream(dir / "bad.json") << "{\"format\": \"startle-sound-onnx/1\", \"onnx\": \"nope.onnx\"}";
  EXPECT_THROW(load_sound_classifier(dir / "bad.json"), std::runtime_error);
  std::ofstream(dir / "notjson.json") << "{";
  EXPECT_THROW(load_sound_classifier(dir / "notjson.json"), std::runtime_error);
}

TEST(SoundOnnx, ExportedNetworkMatchesBuiltinThroughOpenCv) {
  const auto dir = startle::test::scratch_dir("sound-onnx");
  auto model = random_model(4, 9);
  onnx::export_onnx(*model, dir / "model.json");
  ASSERT_TRUE(fs::exists(dir / "model.onnx"));
  auto onnx_model = load_sound_classifier(dir / "model.json");
  EXPECT_EQ(onnx_model->class_names(), model->class_names());
  for (std::uint32_t s = 0; s < 3; ++s) {
    const auto clip = make_clip(static_cast<int>(s % 2), s, 0.4 + 0.5 * s);
    expect_close(onnx_model->classify(clip), model->classify(clip), 1e-4f);
    expect_opencv_matches_eigen(*model, clip);
  }
  // A sidecar whose class list does not match the network's outputs is rejected at load time.
  auto j = nlohmann::json::parse(std::ifstream(dir / "model.json"));
  j["classes"] = {"siren", "dog_bark"};
  std::ofstream(dir / "wrong.json") << j.dump();
  EXPECT_THROW(load_sound_classifier(dir / "wrong.json"), std::runtime_error);
  // NHWC with 3 replicated channels and a resize is a different network input: OpenCV must reject
  // it for this 1-channel network rather than read out of bounds.
  j = nlohmann::json::parse(std::ifstream(dir / "model.json"));
  j["input"]["channels"] = 3;
  std::ofstream(dir / "three.json") << j.dump();
  EXPECT_ANY_THROW(load_sound_classifier(dir / "three.json"));
}

TEST(SoundOnnx, ShippedModelMatchesItsOnnxExport) {
  const auto shipped = startle::test::source_dir() / "models/sound/default/sound_cnn.bin";
  STARTLE_REQUIRE_PATH(shipped);
  const auto dir = startle::test::scratch_dir("sound-onnx-shipped");
  auto builtin = load_builtin_sound_classifier(shipped);
  onnx::export_onnx(*builtin, dir / "shipped.json");
  auto onnx_model = load_sound_classifier(dir / "shipped.json");
  for (std::uint32_t s = 0; s < 2; ++s) {
    const auto clip = make_clip(static_cast<int>(s), s + 20, 5.0);
    expect_close(onnx_model->classify(clip), builtin->classify(clip), 1e-4f);
    expect_opencv_matches_eigen(*builtin, clip);
  }
}
