// The detector commands end to end through the real binary: detect's JSON, eval detector on a
// crafted labelled folder with a known answer, bench detector's keys, and usage errors.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <opencv2/imgcodecs.hpp>

#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace fs = std::filesystem;
using startle::test::run_startle;

namespace {
fs::path yolov5n() { return startle::test::test_models_dir() / "detector" / "yolov5n"; }
const fs::path kPhotos = "/usr/share/darknet/data";
}  // namespace

TEST(DetectorCommands, DetectPrintsBoxesPerImage) {
  STARTLE_REQUIRE_PATH(yolov5n() / "yolov5n_320.onnx");
  STARTLE_REQUIRE_PATH(kPhotos / "person.jpg");
  const auto r = run_startle({"detect", "--model", (yolov5n() / "yolov5n_320.onnx").string(), "--format", "yolov5", "--classes",
                              (yolov5n() / "classes.txt").string(), "--size", "320", (kPhotos / "person.jpg").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  ASSERT_EQ(j.size(), 1u);
  ASSERT_EQ(j.at("results").size(), 1u);
  const auto& res = j["results"][0];
  EXPECT_EQ(res.at("image"), (kPhotos / "person.jpg").string());
  bool person = false;
  for (const auto& d : res.at("detections")) {
    EXPECT_EQ(d.size(), 3u);
    EXPECT_EQ(d.at("box").size(), 4u);
    if (d.at("class") == "person" && d.at("confidence").get<double>() > 0.8) person = true;
  }
  EXPECT_TRUE(person);
}

TEST(DetectorCommands, UsageAndFileErrors) {
  auto r = run_startle({"detect", "--model", "model.onnx", "x.jpg", "--json"});
  EXPECT_EQ(r.exit_code, 2) << r.err;  // bare model without --format
  r = run_startle({"detect", "--model", "side.json", "--format", "yolov5", "x.jpg"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const auto dir = startle::test::scratch_dir("cmd-errors");
  std::ofstream(dir / "side.json") << R"({"format": "yolov5", "model": "absent.onnx", "classes": ["a"]})";
  r = run_startle({"detect", "--model", (dir / "side.json").string(), "x.jpg"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("absent.onnx"), std::string::npos) << r.err;
}

TEST(DetectorCommands, EvalOnCraftedLabelsHasKnownScores) {
  STARTLE_REQUIRE_PATH(yolov5n() / "yolov5n_320.onnx");
  STARTLE_REQUIRE_PATH(kPhotos / "person.jpg");
  // Labels made from the model's own boxes at a high threshold give AP 1 for their classes, and
  // a labelled door (a class the COCO model lacks) gives AP 0: mAP50 = classes / (classes + 1).
  const auto dir = startle::test::scratch_dir("eval-crafted");
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "labels");
  fs::copy_file(kPhotos / "person.jpg", dir / "images" / "person.jpg");
  const auto d = run_startle({"detect", "--model", (yolov5n() / "yolov5n_320.onnx").string(), "--format", "yolov5", "--classes",
                              (yolov5n() / "classes.txt").string(), "--size", "320", "--conf", "0.6",
                              (dir / "images" / "person.jpg").string(), "--json"});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const cv::Mat img = cv::imread((kPhotos / "person.jpg").string());
  std::ofstream(dir / "classes.txt") << "person\ndog\nhorse\nsheep\ndoor\n";
  std::ofstream labels(dir / "labels" / "person.txt");
  std::set<std::string> seen;
  const auto detected = d.last_json();
  for (const auto& det : detected["results"][0]["detections"]) {
    const std::string cls = det["class"];
    const int id = cls == "person" ? 0 : cls == "dog" ? 1 : cls == "horse" ? 2 : 3;
    const auto b = det["box"];
    labels << id << " " << (b[0].get<double>() + b[2].get<double>() / 2) / img.cols << " "
           << (b[1].get<double>() + b[3].get<double>() / 2) / img.rows << " " << b[2].get<double>() / img.cols << " "
           << b[3].get<double>() / img.rows << "\n";
    seen.insert(cls);
  }
  labels << "4 0.5 0.05 0.1 0.05\n";
  labels.close();
  ASSERT_GE(seen.size(), 2u);
  const double n = static_cast<double>(seen.size());
  const auto r = run_startle({"eval", "detector", "--model", (yolov5n() / "yolov5n_320.onnx").string(), "--format", "yolov5",
                              "--classes", (yolov5n() / "classes.txt").string(), "--size", "320", "--images",
                              (dir / "images").string(), "--labels", (dir / "labels").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  EXPECT_EQ(j.size(), 5u);
  EXPECT_NEAR(j.at("map50").get<double>(), n / (n + 1), 1e-9);
  EXPECT_NEAR(j.at("map50_95").get<double>(), n / (n + 1), 1e-9);
  EXPECT_GT(j.at("ms_per_image_median").get<double>(), 0);
  // Per class: the door nobody can find scores 0 with its one box; each class found scores 1.
  EXPECT_DOUBLE_EQ(j.at("per_class").at("door").at("ap50").get<double>(), 0.0);
  EXPECT_EQ(j.at("per_class").at("door").at("n").get<int>(), 1);
  for (const auto& cls : seen) EXPECT_DOUBLE_EQ(j.at("per_class").at(cls).at("ap50").get<double>(), 1.0) << cls;

  // --metadata: the photo's source labels no doors, so its door box says nothing and is not scored.
  auto eval_with = [&](const std::string& metadata) {
    const auto csv = dir / "metadata.csv";
    std::ofstream(csv) << metadata;
    return run_startle({"eval", "detector", "--model", (yolov5n() / "yolov5n_320.onnx").string(), "--format", "yolov5",
                        "--classes", (yolov5n() / "classes.txt").string(), "--size", "320", "--images", (dir / "images").string(),
                        "--labels", (dir / "labels").string(), "--metadata", csv.string(), "--json"});
  };
  const auto masked = eval_with("file,labelled_classes\nimages/person.jpg,person+dog+horse+sheep\n");
  ASSERT_EQ(masked.exit_code, 0) << masked.err;
  EXPECT_NEAR(masked.last_json().at("map50").get<double>(), 1.0, 1e-9);
  EXPECT_FALSE(masked.last_json().at("per_class").contains("door"));
  // A class the labels do not know, or an image without a row, is refused naming the file and line.
  const auto unknown = eval_with("file,labelled_classes\nimages/person.jpg,person+cat\n");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.err.find("metadata.csv:2"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("'cat'"), std::string::npos) << unknown.err;
  const auto missing = eval_with("file,labelled_classes\nimages/other.jpg,person\n");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("person.jpg"), std::string::npos) << missing.err;
}

TEST(DetectorCommands, BenchReportsMedian) {
  STARTLE_REQUIRE_PATH(yolov5n() / "yolov5n_320.onnx");
  const auto r = run_startle({"bench", "detector", "--model", (yolov5n() / "yolov5n_320.onnx").string(), "--format", "yolov5",
                              "--classes", (yolov5n() / "classes.txt").string(), "--size", "320", "--runs", "2", "--warmup",
                              "1", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  ASSERT_EQ(j.size(), 1u);
  EXPECT_GT(j.at("ms_per_image_median").get<double>(), 0);
}
