// The offline default: the ONNX that setup converts from the npm TF.js NanoDet. A golden test
// against reference tensors from the original TF.js graph (tfjs CPU backend, see
// models/detector/nanodet/reference/), and detection of the dog and the person.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "models/detector/detector.hpp"
#include "models/detector/opencv_detector.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::detector;
namespace fs = std::filesystem;

namespace {

fs::path nanodet_dir() { return startle::test::source_dir() / "models" / "detector" / "nanodet"; }

#define REQUIRE_NANODET()                                                                                       \
  do {                                                                                                          \
    if (!fs::exists(nanodet_dir() / "nanodet.onnx"))                                                            \
      GTEST_SKIP() << "models/detector/nanodet/nanodet.onnx is missing: run the setup step "                   \
                      "scripts/setup.d/50-nanodet.sh (or ./scripts/setup.sh), which generates it";             \
  } while (0)

// The same formula as make_reference.mjs: integer maths, then an exact power-of-two division.
float input_value(int c, int h, int w) { return static_cast<float>((h * w * 3 + c * 17 + h + 5 * w) % 256) / 64.f - 2.f; }

float best(const std::vector<Detection>& dets, const std::string& label) {
  float b = 0;
  for (const auto& d : dets)
    if (d.label == label) b = std::max(b, d.confidence);
  return b;
}

}  // namespace

TEST(NanodetDefault, ConverterOutputMatchesTfjsReference) {
  REQUIRE_NANODET();
  std::ifstream in(nanodet_dir() / "reference" / "nanodet_reference.json");
  ASSERT_TRUE(in) << "reference tensors missing";
  const auto ref = nlohmann::json::parse(in);
  const int step = ref.at("step").get<int>();

  const OpenCvDetector det(load_detector_spec(nanodet_dir() / "nanodet.json"));
  const int side = 416;
  const int sizes[] = {1, 3, side, side};
  cv::Mat blob(4, sizes, CV_32F);
  float* p = blob.ptr<float>();
  for (int c = 0; c < 3; ++c)
    for (int h = 0; h < side; ++h)
      for (int w = 0; w < side; ++w) p[(c * side + h) * side + w] = input_value(c, h, w);
  const auto outs = det.forward_raw(blob);
  ASSERT_EQ(outs.size(), ref.at("outputs").size());

  for (const auto& [name, r] : ref.at("outputs").items()) {
    const auto shape = r.at("shape").get<std::vector<int>>();
    // OpenCV may rename outputs; the six shapes are distinct, so match by shape.
    const cv::Mat* got = nullptr;
    for (const auto& [out_name, m] : outs) {
      bool same = m.dims == static_cast<int>(shape.size());
      for (int i = 0; same && i < m.dims; ++i) same = m.size[i] == shape[static_cast<std::size_t>(i)];
      if (same) got = &m;
    }
    ASSERT_NE(got, nullptr) << "no output shaped like " << name;
    const float* v = got->ptr<float>();
    const auto samples = r.at("samples").get<std::vector<double>>();
    ASSERT_EQ(samples.size(), (got->total() + step - 1) / step) << name;
    double worst = 0, sum = 0, sum_sq = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const double diff = std::abs(v[k * step] - samples[k]);
      worst = std::max(worst, diff / (1 + std::abs(samples[k])));
    }
    for (std::size_t i = 0; i < got->total(); ++i) {
      sum += v[i];
      sum_sq += static_cast<double>(v[i]) * v[i];
    }
    EXPECT_LT(worst, 2e-3) << name;
    EXPECT_NEAR(sum, r.at("sum").get<double>(), 1e-4 * (1 + std::abs(r.at("sum").get<double>()))) << name;
    EXPECT_NEAR(sum_sq, r.at("sum_sq").get<double>(), 1e-4 * (1 + r.at("sum_sq").get<double>())) << name;
  }
}

TEST(NanodetDefault, FindsTheDogAndThePerson) {
  REQUIRE_NANODET();
  STARTLE_REQUIRE_PATH("/usr/share/darknet/data/dog.jpg");
  const auto det = load_detector(default_detector_sidecar());
  const auto dog = det->detect(cv::imread("/usr/share/darknet/data/dog.jpg"));
  EXPECT_GT(best(dog, "dog"), 0.35);
  EXPECT_GT(best(dog, "bicycle"), 0.5);
  const auto person = det->detect(cv::imread("/usr/share/darknet/data/person.jpg"));
  EXPECT_GT(best(person, "person"), 0.6);
  EXPECT_GT(best(person, "dog"), 0.35);
  bool human = false;
  for (const auto& d : person) human = human || (d.label == "person" && d.object == "human");
  EXPECT_TRUE(human);
}
