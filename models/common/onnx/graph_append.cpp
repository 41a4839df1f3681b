#include "models/common/onnx/graph_append.hpp"

#include "models/common/onnx/graph_builder.hpp"
#include "models/common/onnx/protobuf_reader.hpp"

namespace startle::onnx {
namespace {

// A model's graph fields: protocol buffers merge repeated occurrences of a message field, so the
// graph is all of them together (one for a plain model, more after append_graph).
std::vector<std::string_view> graphs_of(const std::string& model) {
  ProtoReader r(model);
  ProtoField f;
  std::vector<std::string_view> graphs;
  while (r.next(f))
    if (f.number == field::kModelGraph && f.wire_type == 2) graphs.push_back(f.payload);
  if (graphs.empty()) throw ProtoFormatError("not an ONNX model: no graph");
  return graphs;
}

}  // namespace

std::string append_graph(const std::string& base_model, const std::string& addon_model) {
  graphs_of(base_model);  // the base must be a model too
  std::string kept;
  for (const auto graph : graphs_of(addon_model)) {
    ProtoReader r(graph);
    ProtoField f;
    while (r.next(f)) {
      // The add-on's inputs are the base's tensors; its name would overwrite the base's.
      if (f.number == field::kGraphInput || f.number == field::kGraphName) continue;
      kept.append(f.raw);
    }
  }
  ProtoWriter tail;
  tail.bytes_field(field::kModelGraph, kept);
  return base_model + tail.bytes();
}

std::vector<std::string> graph_input_names(const std::string& model) {
  std::vector<std::string> out;
  for (const auto graph : graphs_of(model)) {
    ProtoReader r(graph);
    ProtoField f;
    while (r.next(f)) {
      if (f.number != field::kGraphInput || f.wire_type != 2) continue;
      ProtoReader value(f.payload);
      ProtoField v;
      while (value.next(v))
        if (v.number == 1 && v.wire_type == 2) out.emplace_back(v.payload);  // ValueInfoProto.name
    }
  }
  return out;
}

}  // namespace startle::onnx
