// Sidecar parsing: the shipped NanoDet sidecar, defaults per format, and clear errors.
#include <gtest/gtest.h>

#include <fstream>

#include "models/detector/detector.hpp"
#include "models/detector/detector_spec.hpp"
#include "models/detector/model_selection.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::detector;
using nlohmann::json;

namespace {

json minimal() { return {{"format", "yolov5"}, {"model", "m.onnx"}, {"classes", {"person", "dog", "tv"}}}; }

std::string error_of(const json& doc) {
  try {
    parse_detector_spec(doc, "/base", "side.json");
  } catch (const DetectorError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(DetectorSpec, ShippedNanodetSidecarParses) {
  const auto s = load_detector_spec(startle::test::source_dir() / "models/detector/nanodet/nanodet.json");
  EXPECT_EQ(s.format, ModelFormat::nanodet);
  EXPECT_EQ(s.input_width, 416);
  EXPECT_EQ(s.class_names.size(), 80u);
  EXPECT_EQ(s.class_map.at("person"), "human");
  EXPECT_EQ(s.class_map.at("tv"), "television");
  EXPECT_EQ(s.model.filename(), "nanodet.onnx");
  EXPECT_FALSE(s.rgb);
}

TEST(DetectorSpec, DefaultsAndPaths) {
  const auto s = parse_detector_spec(minimal(), "/base", "side.json");
  EXPECT_EQ(s.model, std::filesystem::path("/base/m.onnx"));
  EXPECT_EQ(s.resize, ResizeMode::letterbox);
  EXPECT_EQ(s.pad_value, 114);
  EXPECT_TRUE(s.rgb);
  EXPECT_EQ(s.class_map.at("tv"), "television");
  auto doc = minimal();
  doc["class_map"] = {{"dog", "dog"}};
  doc["input"] = {{"width", 320}, {"height", 256}};
  doc["resize"] = "stretch";
  doc["normalisation"] = {{"channels", "bgr"}, {"mean", {1, 2, 3}}, {"std", {4, 5, 6}}};
  const auto t = parse_detector_spec(doc, "/base", "side.json");
  EXPECT_EQ(t.class_map.size(), 1u);
  EXPECT_EQ(t.input_height, 256);
  EXPECT_EQ(t.resize, ResizeMode::stretch);
  EXPECT_FLOAT_EQ(t.std[2], 6);
}

TEST(DetectorSpec, ErrorsNameTheProblem) {
  EXPECT_NE(error_of(json::array()).find("must be a JSON object"), std::string::npos);
  auto d = minimal();
  d["format"] = "yolov9";
  EXPECT_NE(error_of(d).find("unknown model format 'yolov9'"), std::string::npos);
  d = minimal();
  d["colour"] = 1;
  EXPECT_NE(error_of(d).find("unknown key 'colour'"), std::string::npos);
  d = minimal();
  d.erase("classes");
  EXPECT_NE(error_of(d).find("classes"), std::string::npos);
  d = minimal();
  d["class_map"] = {{"cat", "dog"}};
  EXPECT_NE(error_of(d).find("'cat'"), std::string::npos);
  d = minimal();
  d["input"] = {{"width", 100000}, {"height", 10}};
  EXPECT_NE(error_of(d).find("width"), std::string::npos);
  d = minimal();
  d["format"] = "darknet";
  EXPECT_NE(error_of(d).find("weights"), std::string::npos);
  d = minimal();
  d["normalisation"] = {{"std", {1, 0, 1}}};
  EXPECT_NE(error_of(d).find("std"), std::string::npos);
}

TEST(DetectorSpec, UnreadableOrMalformedSidecar) {
  const auto dir = startle::test::scratch_dir("spec");
  EXPECT_THROW(load_detector_spec(dir / "absent.json"), DetectorError);
  std::ofstream(dir / "bad.json") << "{ not json";
  EXPECT_THROW(load_detector_spec(dir / "bad.json"), DetectorError);
  EXPECT_THROW(load_detector(dir / "bad.json"), DetectorError);
}

TEST(ModelSelection, BareFilesNeedFormatAndClasses) {
  EXPECT_THROW(resolve_model_selection({"m.onnx", "", "", 0, ""}), std::invalid_argument);
  EXPECT_THROW(resolve_model_selection({"m.onnx", "yolov5", "", 0, ""}), std::invalid_argument);
  EXPECT_THROW(resolve_model_selection({"m.cfg", "darknet", "c.txt", 0, ""}), std::invalid_argument);
  EXPECT_THROW(resolve_model_selection({"m.json", "yolov5", "", 0, ""}), std::invalid_argument);
  EXPECT_THROW(resolve_model_selection({"m.onnx", "yolo", "c.txt", 0, ""}), std::invalid_argument);
}
