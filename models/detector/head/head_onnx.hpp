// The trained head as an ONNX model (startle's ONNX writer, opset 11 like the converted NanoDet):
// per level, its graph input is the backbone tensor the head reads (named as in the backbone) and
// its output "startle_head_s<stride>" is cells x (classes + 4 x bins): class probabilities (sigmoid
// applied) then the side distributions' logits, the layout decode.cpp reads for NanoDet. Appended
// to the backbone (models/common/onnx/graph_append.hpp) it runs in the backbone's forward pass.
#pragma once
#include <string>
#include <vector>

#include "models/detector/head/gfl_head.hpp"
#include "models/detector/head/target_assignment.hpp"

namespace startle::detector::head {

// `feature_tensors[l]`: the backbone tensors level l reads (concatenated along channels), of
// `tensor_channels[l][k]` channels each.
std::string head_onnx_bytes(const HeadWeights& weights, const std::vector<std::vector<std::string>>& feature_tensors,
                            const std::vector<std::vector<int>>& tensor_channels, const std::vector<LevelGrid>& grids);

std::string head_output_name(int stride);

}  // namespace startle::detector::head
