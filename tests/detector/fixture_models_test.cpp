// Real pretrained fixtures (../shared/models/detector) on Debian darknet's photos: the YOLOv5n
// reference numbers, Darknet and FastestDet finding the dog and the person, and clear errors
// for corrupt files and a sidecar naming the wrong format.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "models/detector/detector.hpp"
#include "models/detector/opencv_detector.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::detector;
namespace fs = std::filesystem;

namespace {

const fs::path kPhotos = "/usr/share/darknet/data";

float best(const std::vector<Detection>& dets, const std::string& label) {
  float b = 0;
  for (const auto& d : dets)
    if (d.label == label) b = std::max(b, d.confidence);
  return b;
}

std::vector<Detection> run(const Detector& det, const std::string& photo) {
  const cv::Mat img = cv::imread((kPhotos / photo).string());
  EXPECT_FALSE(img.empty());
  return det.detect(img);
}

fs::path yolov5n() { return startle::test::test_models_dir() / "detector" / "yolov5n"; }

fs::path write_sidecar(const std::string& name, const nlohmann::json& doc) {
  const auto path = startle::test::scratch_dir("sidecars-" + name) / (name + ".json");
  std::ofstream(path) << doc.dump(2);
  return path;
}

}  // namespace

TEST(FixtureModels, Yolov5n640MatchesReferenceDecoder) {
  STARTLE_REQUIRE_PATH(yolov5n() / "yolov5n_640.onnx");
  STARTLE_REQUIRE_PATH(kPhotos / "dog.jpg");
  const auto sidecar = write_sidecar("yolov5n", {{"format", "yolov5"},
                                                 {"model", (yolov5n() / "yolov5n_640.onnx").string()},
                                                 {"classes_file", (yolov5n() / "classes.txt").string()},
                                                 {"class_map", {{"person", "human"}, {"dog", "dog"}, {"tvmonitor", "television"}}}});
  const auto det = load_detector(sidecar);
  const auto dog = run(*det, "dog.jpg");
  EXPECT_NEAR(best(dog, "dog"), 0.76, 0.02);
  EXPECT_NEAR(best(dog, "car"), 0.70, 0.02);
  EXPECT_NEAR(best(dog, "bicycle"), 0.48, 0.02);
  const auto person = run(*det, "person.jpg");
  EXPECT_NEAR(best(person, "person"), 0.92, 0.02);
  EXPECT_NEAR(best(person, "dog"), 0.85, 0.02);
  EXPECT_NEAR(best(person, "horse"), 0.80, 0.02);
  for (const auto& d : person) {
    EXPECT_EQ(d.object, d.label == "person" ? "human" : d.label == "dog" ? "dog" : "");
    EXPECT_GE(d.box.x, 0);
    EXPECT_LE(d.box.x + d.box.width, 640.f + 1e-3f);
  }
  // The dog sits in the lower left of dog.jpg (768x576).
  for (const auto& d : dog)
    if (d.label == "dog") {
      EXPECT_LT(d.box.x + d.box.width / 2, 300);
      EXPECT_GT(d.box.y + d.box.height / 2, 300);
    }
}

TEST(FixtureModels, DarknetAndFastestDetFindDogAndPerson) {
  const auto models = startle::test::test_models_dir() / "detector";
  STARTLE_REQUIRE_PATH(models / "yolo-fastest-1.1-xl");
  STARTLE_REQUIRE_PATH(models / "fastestdet" / "FastestDet.onnx");
  STARTLE_REQUIRE_PATH(kPhotos / "person.jpg");
  for (const std::string name : {"yolo-fastest-1.1", "yolo-fastest-1.1-xl"}) {
    const auto dir = models / name;
    auto spec = spec_for_model_file(dir / (name + ".cfg"), ModelFormat::darknet, dir / "classes.txt", 320, dir / (name + ".weights"));
    const auto det = make_detector(spec);
    EXPECT_GT(best(run(*det, "dog.jpg"), "dog"), 0.5) << name;
    EXPECT_GT(best(run(*det, "person.jpg"), "person"), 0.5) << name;
  }
  const auto fd = models / "fastestdet";
  const auto det = make_detector(spec_for_model_file(fd / "FastestDet.onnx", ModelFormat::fastestdet, fd / "classes.txt", 0, {}));
  EXPECT_GT(best(run(*det, "dog.jpg"), "dog"), 0.5);
  EXPECT_GT(best(run(*det, "person.jpg"), "person"), 0.5);
}

TEST(FixtureModels, CrossClassSuppressionRemovesSameBoxDuplicates) {
  STARTLE_REQUIRE_PATH(startle::test::test_models_dir() / "detector" / "yolo-fastest-1.1");
  STARTLE_REQUIRE_PATH(kPhotos / "dog.jpg");
  const auto dir = startle::test::test_models_dir() / "detector" / "yolo-fastest-1.1";
  auto spec = spec_for_model_file(dir / "yolo-fastest-1.1.cfg", ModelFormat::darknet, dir / "classes.txt", 320,
                                  dir / "yolo-fastest-1.1.weights");
  // Yolo-Fastest 1.1 scores the dog also as a cat on nearly the same box.
  const auto plain = run(*make_detector(spec), "dog.jpg");
  ASSERT_GT(best(plain, "cat"), 0.3);
  spec.cross_class_iou = 0.7f;
  const auto merged = run(*make_detector(spec), "dog.jpg");
  EXPECT_EQ(best(merged, "cat"), 0.f);
  EXPECT_GT(best(merged, "dog"), 0.5);
}

TEST(FixtureModels, CorruptFilesAndWrongFormatGiveClearErrors) {
  const auto dir = startle::test::scratch_dir("corrupt");
  std::ofstream(dir / "classes.txt") << "a\nb\n";
  std::ofstream(dir / "garbage.onnx") << "this is not a protobuf at all";
  auto expect_error = [](const DetectorSpec& s, const std::string& fragment) {
    try {
      make_detector(s);
      ADD_FAILURE() << "no error for " << s.model;
    } catch (const DetectorError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error(spec_for_model_file(dir / "garbage.onnx", ModelFormat::yolov5, dir / "classes.txt", 0, {}), "cannot load");
  expect_error(spec_for_model_file(dir / "missing.onnx", ModelFormat::yolov5, dir / "classes.txt", 0, {}), "not found");
  std::ofstream(dir / "bad.cfg") << "[net]\nwidth=abc\n[bogus]\n";
  std::ofstream(dir / "bad.weights") << "xx";
  expect_error(spec_for_model_file(dir / "bad.cfg", ModelFormat::darknet, dir / "classes.txt", 0, dir / "bad.weights"), "cannot load");

  STARTLE_REQUIRE_PATH(yolov5n() / "yolov5n_320.onnx");
  // Truncated copy of a real model (kept in the scratch dir, never in the repo).
  {
    std::ifstream in(yolov5n() / "yolov5n_320.onnx", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir / "truncated.onnx", std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  expect_error(spec_for_model_file(dir / "truncated.onnx", ModelFormat::yolov5, yolov5n() / "classes.txt", 320, {}), "cannot load");
  // A sidecar naming the wrong format, the wrong class count, or the wrong input size.
  expect_error(spec_for_model_file(yolov5n() / "yolov5n_320.onnx", ModelFormat::yolov8, yolov5n() / "classes.txt", 320, {}), "do not fit");
  expect_error(spec_for_model_file(yolov5n() / "yolov5n_320.onnx", ModelFormat::nanodet, yolov5n() / "classes.txt", 320, {}), "do not fit");
  expect_error(spec_for_model_file(yolov5n() / "yolov5n_320.onnx", ModelFormat::yolov5, dir / "classes.txt", 320, {}), "2 classes");
  expect_error(spec_for_model_file(yolov5n() / "yolov5n_320.onnx", ModelFormat::yolov5, yolov5n() / "classes.txt", 416, {}), "");
}
