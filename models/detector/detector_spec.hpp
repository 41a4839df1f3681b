// The JSON sidecar that describes a detection model: file(s), output format, input size,
// preprocessing (letterbox/stretch, channel order, mean/std), class names and the class map to
// the fear module's scene objects, and post-processing thresholds.
#pragma once
#include <array>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace startle::detector {

enum class ModelFormat { yolov5, yolov8, darknet, nanodet, fastestdet };
enum class ResizeMode { letterbox, stretch };

struct DetectorSpec {
  ModelFormat format = ModelFormat::yolov5;
  std::filesystem::path model;    // .onnx, or the Darknet .cfg
  std::filesystem::path weights;  // Darknet .weights (empty otherwise)
  int input_width = 640, input_height = 640;
  ResizeMode resize = ResizeMode::letterbox;
  int pad_value = 114;
  bool centre_padding = true;
  bool rgb = true;                          // feed R,G,B (else B,G,R)
  std::array<float, 3> mean{0.f, 0.f, 0.f};  // in the fed channel order, on 0..255 pixels
  std::array<float, 3> std{255.f, 255.f, 255.f};
  std::vector<std::string> class_names;
  std::map<std::string, std::string> class_map;  // model class -> scene object
  float confidence_threshold = 0.25f;
  float nms_iou = 0.45f;
  float cross_class_iou = 0.f;  // > 0: also drop a lower-scored box of another class overlapping this much
  int max_detections = 300;
  std::vector<int> strides{8, 16, 32};  // NanoDet
  int reg_max = 10;                     // NanoDet distribution bins - 1
  // NanoDet: the backbone tensors (per stride, one or more of that grid size) that a head trained
  // by `startle train detector` reads, and such a head: an ONNX model appended to `model` at load time, whose classes are the
  // last `extra_classes` of class_names (e.g. door and window after COCO's 80).
  std::vector<std::vector<std::string>> feature_tensors;  // per stride, concatenated along channels
  std::filesystem::path extra_head;
  int extra_classes = 0;
  float extra_yield_iou = 0.f;  // > 0: an extra-head box overlapping a base-class box this much is dropped
  int base_classes() const { return static_cast<int>(class_names.size()) - extra_classes; }
};

ModelFormat parse_model_format(const std::string& name);
std::string to_string(ModelFormat format);

// The usual preprocessing of each format (what its exporters/trainers use).
DetectorSpec default_spec(ModelFormat format);

// Parses a sidecar document; relative paths resolve against `base_dir`. Unknown keys, wrong
// types and out-of-range values are errors naming `origin`.
DetectorSpec parse_detector_spec(const nlohmann::json& doc, const std::filesystem::path& base_dir,
                                 const std::string& origin);
DetectorSpec load_detector_spec(const std::filesystem::path& sidecar_json);

// One class name per line (blank trailing lines ignored).
std::vector<std::string> read_class_names(const std::filesystem::path& file);

// COCO names -> the paper's scene objects (person->human, tv->television, dog->dog, and door /
// window for models that have them).
std::map<std::string, std::string> default_class_map();

// The scene objects a detector can report: its class map's targets for classes the model has,
// sorted, without duplicates.
std::vector<std::string> reportable_objects(const DetectorSpec& spec);

}  // namespace startle::detector

namespace startle::detector {

// A spec for a bare model file without a sidecar: the format's usual preprocessing, class names
// from `classes_file`, square input `size` (0: the format's default), Darknet `weights`.
DetectorSpec spec_for_model_file(const std::filesystem::path& model, ModelFormat format,
                                 const std::filesystem::path& classes_file, int size,
                                 const std::filesystem::path& weights);

}  // namespace startle::detector
