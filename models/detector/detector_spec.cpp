#include "models/detector/detector_spec.hpp"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "models/detector/detector.hpp"

namespace startle::detector {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw DetectorError(origin + ": " + what);
}

void check_keys(const json& obj, const std::set<std::string>& allowed, const std::string& origin,
                const std::string& where) {
  if (!obj.is_object()) fail(origin, where.empty() ? "the sidecar must be a JSON object" : "'" + where + "' must be an object");
  for (const auto& [key, value] : obj.items()) {
    (void)value;
    if (!allowed.count(key)) fail(origin, "unknown key '" + where + (where.empty() ? "" : ".") + key + "'");
  }
}

double number(const json& obj, const std::string& key, double lo, double hi, const std::string& origin) {
  const auto& v = obj.at(key);
  if (!v.is_number()) fail(origin, "'" + key + "' must be a number");
  const double d = v.get<double>();
  if (!(d >= lo && d <= hi)) fail(origin, "'" + key + "' = " + std::to_string(d) + " is outside [" +
                                              std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return d;
}

int integer(const json& obj, const std::string& key, int lo, int hi, const std::string& origin) {
  const auto& v = obj.at(key);
  if (!v.is_number_integer()) fail(origin, "'" + key + "' must be an integer");
  const auto i = v.get<long long>();
  if (i < lo || i > hi) fail(origin, "'" + key + "' = " + std::to_string(i) + " is outside [" + std::to_string(lo) +
                                         ", " + std::to_string(hi) + "]");
  return static_cast<int>(i);
}

std::string text(const json& obj, const std::string& key, const std::string& origin) {
  const auto& v = obj.at(key);
  if (!v.is_string() || v.get<std::string>().empty()) fail(origin, "'" + key + "' must be a non-empty string");
  return v.get<std::string>();
}

std::array<float, 3> triple(const json& obj, const std::string& key, const std::string& origin, bool positive) {
  const auto& v = obj.at(key);
  if (!v.is_array() || v.size() != 3) fail(origin, "'" + key + "' must be an array of 3 numbers");
  std::array<float, 3> out{};
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number()) fail(origin, "'" + key + "' must be an array of 3 numbers");
    out[i] = v[i].get<float>();
    if (positive && !(out[i] > 0)) fail(origin, "'" + key + "' values must be > 0");
  }
  return out;
}

}  // namespace

ModelFormat parse_model_format(const std::string& name) {
  if (name == "yolov5") return ModelFormat::yolov5;
  if (name == "yolov8") return ModelFormat::yolov8;
  if (name == "darknet") return ModelFormat::darknet;
  if (name == "nanodet") return ModelFormat::nanodet;
  if (name == "fastestdet") return ModelFormat::fastestdet;
  throw DetectorError("unknown model format '" + name + "' (expected yolov5, yolov8, darknet, nanodet or fastestdet)");
}

std::string to_string(ModelFormat format) {
  switch (format) {
    case ModelFormat::yolov5: return "yolov5";
    case ModelFormat::yolov8: return "yolov8";
    case ModelFormat::darknet: return "darknet";
    case ModelFormat::nanodet: return "nanodet";
    case ModelFormat::fastestdet: return "fastestdet";
  }
  return "?";
}

DetectorSpec default_spec(ModelFormat format) {
  DetectorSpec s;
  s.format = format;
  s.class_map = default_class_map();
  switch (format) {
    case ModelFormat::yolov5:
    case ModelFormat::yolov8:
      break;  // Ultralytics: letterbox 640, centred padding 114, RGB / 255
    case ModelFormat::darknet:
      s.input_width = s.input_height = 416;
      s.resize = ResizeMode::stretch;
      break;
    case ModelFormat::fastestdet:
      s.input_width = s.input_height = 352;
      s.resize = ResizeMode::stretch;
      s.rgb = false;
      break;
    case ModelFormat::nanodet:
      s.input_width = s.input_height = 416;
      s.resize = ResizeMode::stretch;
      s.rgb = false;
      s.mean = {103.53f, 116.28f, 123.675f};
      s.std = {57.375f, 57.12f, 58.395f};
      break;
  }
  return s;
}

std::vector<std::string> read_class_names(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw DetectorError("cannot read class names file " + file.string());
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    names.push_back(line);
    if (names.size() > 100000) throw DetectorError(file.string() + ": too many class names");
  }
  while (!names.empty() && names.back().empty()) names.pop_back();
  if (names.empty()) throw DetectorError(file.string() + ": no class names");
  for (const auto& n : names)
    if (n.empty()) throw DetectorError(file.string() + ": empty class name line");
  return names;
}

std::map<std::string, std::string> default_class_map() {
  return {{"person", "human"}, {"tv", "television"}, {"tvmonitor", "television"}, {"dog", "dog"},
          {"door", "door"},    {"window", "window"}};
}

std::vector<std::string> reportable_objects(const DetectorSpec& spec) {
  std::set<std::string> out;
  for (const auto& [model_class, object] : spec.class_map)
    if (!object.empty() && std::find(spec.class_names.begin(), spec.class_names.end(), model_class) != spec.class_names.end())
      out.insert(object);
  return {out.begin(), out.end()};
}

DetectorSpec parse_detector_spec(const json& doc, const std::filesystem::path& base_dir, const std::string& origin) {
  check_keys(doc,
             {"format", "model", "weights", "input", "resize", "letterbox", "normalisation", "classes",
              "classes_file", "class_map", "confidence_threshold", "nms_iou", "cross_class_iou",
              "max_detections", "nanodet", "description"},
             origin, "");
  if (!doc.contains("format")) fail(origin, "missing 'format'");
  if (!doc.contains("model")) fail(origin, "missing 'model'");
  DetectorSpec s;
  try {
    s = default_spec(parse_model_format(text(doc, "format", origin)));
  } catch (const DetectorError& e) {
    fail(origin, e.what());
  }
  auto resolve = [&](const std::string& p) {
    std::filesystem::path path(p);
    return path.is_absolute() ? path : (base_dir / path).lexically_normal();
  };
  s.model = resolve(text(doc, "model", origin));
  if (doc.contains("weights")) s.weights = resolve(text(doc, "weights", origin));
  if (s.format == ModelFormat::darknet && s.weights.empty()) fail(origin, "a darknet model needs 'weights'");
  if (doc.contains("input")) {
    const auto& in = doc["input"];
    check_keys(in, {"width", "height"}, origin, "input");
    if (!in.contains("width") || !in.contains("height")) fail(origin, "'input' needs width and height");
    s.input_width = integer(in, "width", 16, 4096, origin);
    s.input_height = integer(in, "height", 16, 4096, origin);
  }
  if (doc.contains("resize")) {
    const auto r = text(doc, "resize", origin);
    if (r == "letterbox") s.resize = ResizeMode::letterbox;
    else if (r == "stretch") s.resize = ResizeMode::stretch;
    else fail(origin, "'resize' must be letterbox or stretch, not '" + r + "'");
  }
  if (doc.contains("letterbox")) {
    const auto& lb = doc["letterbox"];
    check_keys(lb, {"pad_value", "centre"}, origin, "letterbox");
    if (lb.contains("pad_value")) s.pad_value = integer(lb, "pad_value", 0, 255, origin);
    if (lb.contains("centre")) {
      if (!lb["centre"].is_boolean()) fail(origin, "'letterbox.centre' must be true or false");
      s.centre_padding = lb["centre"].get<bool>();
    }
  }
  if (doc.contains("normalisation")) {
    const auto& n = doc["normalisation"];
    check_keys(n, {"channels", "mean", "std"}, origin, "normalisation");
    if (n.contains("channels")) {
      const auto c = text(n, "channels", origin);
      if (c != "rgb" && c != "bgr") fail(origin, "'normalisation.channels' must be rgb or bgr");
      s.rgb = c == "rgb";
    }
    if (n.contains("mean")) s.mean = triple(n, "mean", origin, false);
    if (n.contains("std")) s.std = triple(n, "std", origin, true);
  }
  if (doc.contains("classes") == doc.contains("classes_file"))
    fail(origin, "give exactly one of 'classes' (a list) or 'classes_file'");
  if (doc.contains("classes")) {
    const auto& c = doc["classes"];
    if (!c.is_array() || c.empty()) fail(origin, "'classes' must be a non-empty array of names");
    for (const auto& name : c) {
      if (!name.is_string() || name.get<std::string>().empty()) fail(origin, "'classes' entries must be non-empty strings");
      s.class_names.push_back(name.get<std::string>());
    }
  } else {
    s.class_names = read_class_names(resolve(text(doc, "classes_file", origin)));
  }
  if (doc.contains("nanodet")) {
    const auto& nd = doc["nanodet"];
    check_keys(nd, {"strides", "reg_max", "features", "extra_head"}, origin, "nanodet");
    if (s.format != ModelFormat::nanodet) fail(origin, "'nanodet' settings need format nanodet");
    if (nd.contains("reg_max")) s.reg_max = integer(nd, "reg_max", 1, 64, origin);
    if (nd.contains("strides")) {
      if (!nd["strides"].is_array() || nd["strides"].empty() || nd["strides"].size() > 8)
        fail(origin, "'nanodet.strides' must be a list of 1..8 integers");
      s.strides.clear();
      for (const auto& v : nd["strides"]) {
        if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 256) fail(origin, "bad 'nanodet.strides' entry");
        s.strides.push_back(v.get<int>());
      }
    }
    if (nd.contains("features")) {
      const auto& f = nd["features"];
      if (!f.is_array() || f.size() != s.strides.size())
        fail(origin, "'nanodet.features' must list the backbone tensors of each stride (a name or a list of names)");
      for (const auto& entry : f) {
        std::vector<std::string> names;
        for (const auto& name : entry.is_array() ? entry : nlohmann::json::array({entry})) {
          if (!name.is_string() || name.get<std::string>().empty()) fail(origin, "'nanodet.features' entries must be tensor names");
          names.push_back(name.get<std::string>());
        }
        if (names.empty() || names.size() > 8) fail(origin, "'nanodet.features': 1..8 tensors per stride");
        s.feature_tensors.push_back(std::move(names));
      }
    }
    if (nd.contains("extra_head")) {
      const auto& h = nd["extra_head"];
      check_keys(h, {"onnx", "classes", "yield_iou"}, origin, "nanodet.extra_head");
      if (h.contains("yield_iou")) s.extra_yield_iou = static_cast<float>(number(h, "yield_iou", 0, 1, origin));
      if (!h.contains("onnx") || !h.contains("classes")) fail(origin, "'nanodet.extra_head' needs onnx and classes");
      s.extra_head = resolve(text(h, "onnx", origin));
      const auto& c = h["classes"];
      if (!c.is_array() || c.empty() || c.size() > 8) fail(origin, "'nanodet.extra_head.classes' must list 1..8 class names");
      for (const auto& name : c) {
        if (!name.is_string() || name.get<std::string>().empty()) fail(origin, "'nanodet.extra_head.classes' entries must be non-empty strings");
        if (std::find(s.class_names.begin(), s.class_names.end(), name.get<std::string>()) != s.class_names.end())
          fail(origin, "extra head class '" + name.get<std::string>() + "' is already one of the model's classes");
        s.class_names.push_back(name.get<std::string>());
      }
      s.extra_classes = static_cast<int>(c.size());
      if (s.extra_classes + 4 * (s.reg_max + 1) == s.base_classes())
        fail(origin, "the extra head's output width equals the base class count; the outputs could not be told apart");
    }
  }
  if (doc.contains("class_map")) {
    const auto& m = doc["class_map"];
    if (!m.is_object()) fail(origin, "'class_map' must be an object {model class: scene object}");
    s.class_map.clear();
    for (const auto& [k, v] : m.items()) {
      if (!v.is_string()) fail(origin, "class_map['" + k + "'] must be a string");
      if (std::find(s.class_names.begin(), s.class_names.end(), k) == s.class_names.end())
        fail(origin, "class_map names '" + k + "', which is not one of the model's classes");
      s.class_map[k] = v.get<std::string>();
    }
  }
  if (doc.contains("confidence_threshold")) s.confidence_threshold = static_cast<float>(number(doc, "confidence_threshold", 0, 1, origin));
  if (doc.contains("nms_iou")) s.nms_iou = static_cast<float>(number(doc, "nms_iou", 0, 1, origin));
  if (doc.contains("cross_class_iou")) s.cross_class_iou = static_cast<float>(number(doc, "cross_class_iou", 0, 1, origin));
  if (doc.contains("max_detections")) s.max_detections = integer(doc, "max_detections", 1, 100000, origin);
  return s;
}

DetectorSpec load_detector_spec(const std::filesystem::path& sidecar_json) {
  std::ifstream in(sidecar_json);
  if (!in) throw DetectorError("cannot read detector sidecar " + sidecar_json.string());
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    throw DetectorError(sidecar_json.string() + ": not valid JSON (" + e.what() + ")");
  }
  return parse_detector_spec(doc, sidecar_json.parent_path(), sidecar_json.string());
}

}  // namespace startle::detector

namespace startle::detector {

DetectorSpec spec_for_model_file(const std::filesystem::path& model, ModelFormat format,
                                 const std::filesystem::path& classes_file, int size,
                                 const std::filesystem::path& weights) {
  DetectorSpec s = default_spec(format);
  s.model = model;
  s.weights = weights;
  if (format == ModelFormat::darknet && weights.empty()) throw DetectorError("a darknet model needs --weights FILE.weights");
  if (size != 0) {
    if (size < 16 || size > 4096) throw DetectorError("input size " + std::to_string(size) + " is outside [16, 4096]");
    s.input_width = s.input_height = size;
  }
  s.class_names = read_class_names(classes_file);
  return s;
}

}  // namespace startle::detector
