// One ONNX model that runs a base network and an add-on that reads the base's internal tensors
// (startle's door/window head on NanoDet's features): the add-on's nodes, initialisers and
// outputs join the base graph, so a single forward pass computes both. The add-on is a complete
// ONNX model of its own whose graph inputs name the base tensors it reads; those inputs are dropped
// (the base computes them). Protocol buffers merge a repeated embedded message field by
// concatenation, so the result is the base bytes followed by one more `graph` field holding the
// add-on's nodes, initialisers and outputs: the base is not re-encoded and stays bit for bit.
#pragma once
#include <string>
#include <vector>

namespace startle::onnx {

// Throws ProtoFormatError when `addon_model` is not a ModelProto with a graph.
std::string append_graph(const std::string& base_model, const std::string& addon_model);

// The names of a model's graph inputs (for checks and error messages).
std::vector<std::string> graph_input_names(const std::string& model);

}  // namespace startle::onnx
