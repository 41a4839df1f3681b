#include "models/sound/onnx/onnx_export.hpp"

#include <fstream>
#include <stdexcept>

#include "models/sound/onnx/protobuf_writer.hpp"

namespace startle::sound::onnx {
namespace {

// ONNX field numbers (onnx.proto, IR version 8).
constexpr int kModelIrVersion = 1, kModelProducerName = 2, kModelProducerVersion = 3, kModelGraph = 7, kModelOpset = 8;
constexpr int kOpsetVersion = 2;
constexpr int kGraphNode = 1, kGraphName = 2, kGraphInitializer = 5, kGraphInput = 11, kGraphOutput = 12;
constexpr int kNodeInput = 1, kNodeOutput = 2, kNodeName = 3, kNodeOpType = 4, kNodeAttribute = 5;
constexpr int kAttrName = 1, kAttrF = 2, kAttrI = 3, kAttrInts = 8, kAttrType = 20;
constexpr int kAttrTypeFloat = 1, kAttrTypeInt = 2, kAttrTypeInts = 7;
constexpr int kTensorDims = 1, kTensorDataType = 2, kTensorName = 8, kTensorRawData = 9;
constexpr int kValueName = 1, kValueType = 2, kTypeTensor = 1, kTensorTypeElem = 1, kTensorTypeShape = 2;
constexpr int kShapeDim = 1, kDimValue = 1;
constexpr int kFloat = 1;

struct Attr {
  std::string name;
  int type;
  float f = 0;
  std::int64_t i = 0;
  std::vector<std::int64_t> ints;
};

class GraphBuilder {
 public:
  void node(const std::string& op, const std::vector<std::string>& in, const std::string& out, const std::vector<Attr>& attrs = {}) {
    ProtoWriter n;
    for (const auto& s : in) n.bytes_field(kNodeInput, s);
    n.bytes_field(kNodeOutput, out);
    n.bytes_field(kNodeName, out + "_" + op);
    n.bytes_field(kNodeOpType, op);
    for (const auto& a : attrs) {
      ProtoWriter w;
      w.bytes_field(kAttrName, a.name);
      if (a.type == kAttrTypeFloat) w.float_field(kAttrF, a.f);
      if (a.type == kAttrTypeInt) w.varint_field(kAttrI, static_cast<std::uint64_t>(a.i));
      if (a.type == kAttrTypeInts)
        for (auto v : a.ints) w.varint_field(kAttrInts, static_cast<std::uint64_t>(v));
      w.varint_field(kAttrType, static_cast<std::uint64_t>(a.type));
      n.message_field(kNodeAttribute, w);
    }
    graph_.message_field(kGraphNode, n);
  }
  void initializer(const std::string& name, const std::vector<std::int64_t>& dims, const std::vector<float>& values) {
    std::int64_t count = 1;
    for (auto d : dims) count *= d;
    if (count != static_cast<std::int64_t>(values.size())) throw std::logic_error("onnx export: " + name + " has the wrong size");
    ProtoWriter t;
    for (auto d : dims) t.varint_field(kTensorDims, static_cast<std::uint64_t>(d));
    t.varint_field(kTensorDataType, kFloat);
    t.bytes_field(kTensorName, name);
    t.bytes_field(kTensorRawData, std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float)));  // little-endian host
    graph_.message_field(kGraphInitializer, t);
  }
  void value_info(int field, const std::string& name, const std::vector<std::int64_t>& dims) {
    ProtoWriter shape;
    for (auto d : dims) {
      ProtoWriter dim;
      dim.varint_field(kDimValue, static_cast<std::uint64_t>(d));
      shape.message_field(kShapeDim, dim);
    }
    ProtoWriter tensor_type;
    tensor_type.varint_field(kTensorTypeElem, kFloat);
    tensor_type.message_field(kTensorTypeShape, shape);
    ProtoWriter type;
    type.message_field(kTypeTensor, tensor_type);
    ProtoWriter v;
    v.bytes_field(kValueName, name);
    v.message_field(kValueType, type);
    graph_.message_field(field, v);
  }
  ProtoWriter& graph() { return graph_; }

 private:
  ProtoWriter graph_;
};

}  // namespace

std::string onnx_model_bytes(const nn::CnnWeights& w) {
  w.arch.validate();
  GraphBuilder g;
  g.graph().bytes_field(kGraphName, "startle_sound_cnn");
  std::string x = "logmel";
  for (std::size_t i = 0; i < w.convs.size(); ++i) {
    const auto& c = w.convs[i];
    const std::string p = "conv" + std::to_string(i);
    g.initializer(p + ".weight", {c.cout, c.cin, 3, 3}, c.w);
    g.initializer(p + ".bias", {c.cout}, c.b);
    g.node("Conv", {x, p + ".weight", p + ".bias"}, p, {{"kernel_shape", kAttrTypeInts, 0, 0, {3, 3}}, {"pads", kAttrTypeInts, 0, 0, {1, 1, 1, 1}}});
    g.node("Relu", {p}, p + "_relu");
    x = p + "_relu";
    if (i + 1 < w.convs.size()) {
      g.node("MaxPool", {x}, p + "_pool", {{"kernel_shape", kAttrTypeInts, 0, 0, {2, 2}}, {"strides", kAttrTypeInts, 0, 0, {2, 2}}});
      x = p + "_pool";
    }
  }
  g.node("GlobalAveragePool", {x}, "gap");
  g.node("GlobalMaxPool", {x}, "gmp");
  g.node("Concat", {"gap", "gmp"}, "pooled", {{"axis", kAttrTypeInt, 0, 1, {}}});
  g.node("Flatten", {"pooled"}, "features", {{"axis", kAttrTypeInt, 0, 1, {}}});
  const std::int64_t feat = 2 * w.arch.channels.back();
  g.initializer("dense1.weight", {w.arch.dense_units, feat}, w.dense1_w);
  g.initializer("dense1.bias", {w.arch.dense_units}, w.dense1_b);
  g.node("Gemm", {"features", "dense1.weight", "dense1.bias"}, "dense1", {{"transB", kAttrTypeInt, 0, 1, {}}});
  g.node("LeakyRelu", {"dense1"}, "dense1_act", {{"alpha", kAttrTypeFloat, w.arch.leaky_slope, 0, {}}});
  g.initializer("dense2.weight", {w.arch.n_classes, w.arch.dense_units}, w.dense2_w);
  g.initializer("dense2.bias", {w.arch.n_classes}, w.dense2_b);
  g.node("Gemm", {"dense1_act", "dense2.weight", "dense2.bias"}, "logits", {{"transB", kAttrTypeInt, 0, 1, {}}});
  g.node("Softmax", {"logits"}, "probabilities", {{"axis", kAttrTypeInt, 0, 1, {}}});
  g.value_info(kGraphInput, "logmel", {1, 1, w.arch.n_mels, w.arch.frames});
  g.value_info(kGraphOutput, "probabilities", {1, w.arch.n_classes});

  ProtoWriter model;
  model.varint_field(kModelIrVersion, 8);
  model.bytes_field(kModelProducerName, "startle");
  model.bytes_field(kModelProducerVersion, STARTLE_VERSION);
  model.message_field(kModelGraph, g.graph());
  ProtoWriter opset;
  opset.varint_field(kOpsetVersion, 13);
  model.message_field(kModelOpset, opset);
  return model.bytes();
}

void export_onnx(const BuiltinSoundClassifier& model, const std::filesystem::path& sidecar_json) {
  auto onnx_file = sidecar_json;
  onnx_file.replace_extension(".onnx");
  if (sidecar_json.has_parent_path()) std::filesystem::create_directories(sidecar_json.parent_path());
  {
    std::ofstream out(onnx_file, std::ios::binary);
    const std::string bytes = onnx_model_bytes(model.model().weights());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error(onnx_file.string() + ": cannot write");
  }
  const auto& a = model.model().arch();
  nlohmann::json sidecar{{"format", "startle-sound-onnx/1"},
                         {"onnx", onnx_file.filename().string()},
                         {"classes", model.class_names()},
                         {"frontend", frontend_to_json(model.frontend())},
                         {"input", {{"name", "logmel"}, {"layout", "nchw"}, {"height", a.n_mels}, {"width", a.frames}, {"channels", 1},
                                    {"freq_axis", "low_first"}, {"scale", 1.0}, {"offset", 0.0}}},
                         {"output", "probabilities"}};
  std::ofstream out(sidecar_json);
  out << sidecar.dump(2) << "\n";
  if (!out) throw std::runtime_error(sidecar_json.string() + ": cannot write");
}

}  // namespace startle::sound::onnx
