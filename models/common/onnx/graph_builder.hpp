// Writes ONNX GraphProto / ModelProto bytes for startle's own exporters (the sound network, the
// detector's door/window head) with the field numbers of onnx.proto, without a protobuf
// dependency.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "models/common/onnx/protobuf_writer.hpp"

namespace startle::onnx {

// onnx.proto field numbers (IR version 8) the exporters and the graph merger use.
namespace field {
constexpr int kModelIrVersion = 1, kModelProducerName = 2, kModelProducerVersion = 3, kModelGraph = 7, kModelOpset = 8;
constexpr int kGraphNode = 1, kGraphName = 2, kGraphInitializer = 5, kGraphInput = 11, kGraphOutput = 12;
}  // namespace field

struct Attr {
  enum class Type { floating = 1, integer = 2, integers = 7 };
  std::string name;
  Type type = Type::integer;
  float f = 0;
  std::int64_t i = 0;
  std::vector<std::int64_t> ints;

  static Attr of_float(std::string n, float v) { return {std::move(n), Type::floating, v, 0, {}}; }
  static Attr of_int(std::string n, std::int64_t v) { return {std::move(n), Type::integer, 0, v, {}}; }
  static Attr of_ints(std::string n, std::vector<std::int64_t> v) { return {std::move(n), Type::integers, 0, 0, std::move(v)}; }
};

class GraphBuilder {
 public:
  explicit GraphBuilder(const std::string& name);
  // One node with one output, named after its output.
  void node(const std::string& op, const std::vector<std::string>& inputs, const std::string& output, const std::vector<Attr>& attrs = {});
  // A float32 tensor; throws std::logic_error when `values` does not fill `dims`.
  void initializer(const std::string& name, const std::vector<std::int64_t>& dims, const std::vector<float>& values);
  void input(const std::string& name, const std::vector<std::int64_t>& dims) { value_info(field::kGraphInput, name, dims); }
  void output(const std::string& name, const std::vector<std::int64_t>& dims) { value_info(field::kGraphOutput, name, dims); }
  const ProtoWriter& graph() const { return graph_; }

 private:
  void value_info(int field, const std::string& name, const std::vector<std::int64_t>& dims);
  ProtoWriter graph_;
};

// A ModelProto holding `graph` at the default-domain `opset`, produced by startle.
std::string model_bytes(const GraphBuilder& graph, int opset);

}  // namespace startle::onnx
