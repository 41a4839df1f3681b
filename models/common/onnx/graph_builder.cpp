#include "models/common/onnx/graph_builder.hpp"

#include <stdexcept>

namespace startle::onnx {
namespace {

constexpr int kOpsetVersion = 2;
constexpr int kNodeInput = 1, kNodeOutput = 2, kNodeName = 3, kNodeOpType = 4, kNodeAttribute = 5;
constexpr int kAttrName = 1, kAttrF = 2, kAttrI = 3, kAttrInts = 8, kAttrType = 20;
constexpr int kTensorDims = 1, kTensorDataType = 2, kTensorName = 8, kTensorRawData = 9;
constexpr int kValueName = 1, kValueType = 2, kTypeTensor = 1, kTensorTypeElem = 1, kTensorTypeShape = 2;
constexpr int kShapeDim = 1, kDimValue = 1;
constexpr int kFloat = 1;

}  // namespace

GraphBuilder::GraphBuilder(const std::string& name) { graph_.bytes_field(field::kGraphName, name); }

void GraphBuilder::node(const std::string& op, const std::vector<std::string>& inputs, const std::string& output,
                        const std::vector<Attr>& attrs) {
  ProtoWriter n;
  for (const auto& s : inputs) n.bytes_field(kNodeInput, s);
  n.bytes_field(kNodeOutput, output);
  n.bytes_field(kNodeName, output + "_" + op);
  n.bytes_field(kNodeOpType, op);
  for (const auto& a : attrs) {
    ProtoWriter w;
    w.bytes_field(kAttrName, a.name);
    if (a.type == Attr::Type::floating) w.float_field(kAttrF, a.f);
    if (a.type == Attr::Type::integer) w.varint_field(kAttrI, static_cast<std::uint64_t>(a.i));
    if (a.type == Attr::Type::integers)
      for (auto v : a.ints) w.varint_field(kAttrInts, static_cast<std::uint64_t>(v));
    w.varint_field(kAttrType, static_cast<std::uint64_t>(a.type));
    n.message_field(kNodeAttribute, w);
  }
  graph_.message_field(field::kGraphNode, n);
}

void GraphBuilder::initializer(const std::string& name, const std::vector<std::int64_t>& dims, const std::vector<float>& values) {
  std::int64_t count = 1;
  for (auto d : dims) count *= d;
  if (count != static_cast<std::int64_t>(values.size())) throw std::logic_error("onnx export: " + name + " has the wrong size");
  ProtoWriter t;
  for (auto d : dims) t.varint_field(kTensorDims, static_cast<std::uint64_t>(d));
  t.varint_field(kTensorDataType, kFloat);
  t.bytes_field(kTensorName, name);
  t.bytes_field(kTensorRawData, std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float)));  // little-endian host
  graph_.message_field(field::kGraphInitializer, t);
}

void GraphBuilder::value_info(int field, const std::string& name, const std::vector<std::int64_t>& dims) {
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

std::string model_bytes(const GraphBuilder& graph, int opset) {
  ProtoWriter model;
  model.varint_field(field::kModelIrVersion, 8);
  model.bytes_field(field::kModelProducerName, "startle");
  model.bytes_field(field::kModelProducerVersion, STARTLE_VERSION);
  model.message_field(field::kModelGraph, graph.graph());
  ProtoWriter op;
  op.varint_field(kOpsetVersion, static_cast<std::uint64_t>(opset));
  model.message_field(field::kModelOpset, op);
  return model.bytes();
}

}  // namespace startle::onnx
