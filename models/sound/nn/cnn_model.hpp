// The built-in sound network, forward only: conv3x3(+folded batch norm)/ReLU/max-pool blocks,
// global mean+max pooling, a LeakyReLU dense layer and a linear output. This is all that
// inference needs; the trainer (models/sound/train) produces these weights but is never used here.
#pragma once
#include <cstdint>
#include <vector>

#include "models/common/tensor_archive.hpp"

namespace startle::sound::nn {

struct CnnArch {
  int n_mels = 64;
  int frames = 200;                     // time frames per input window
  // One conv block each; 2x2 max-pool after all but the last. The default is the shipped model's
  // (5-fold CV, seed 1, 60 epochs: accuracy 0.89 vs 0.83 for {8, 16, 32, 64} / 64; models/sound/default/MODEL.md).
  std::vector<int> channels{12, 24, 48, 96};
  int dense_units = 96;
  float leaky_slope = 0.1f;
  int n_classes = 0;

  // Throws std::invalid_argument when the sizes are absurd or do not survive the pooling.
  void validate() const;
  int pooled_mels() const { return n_mels >> (channels.size() - 1); }
  int pooled_frames() const { return frames >> (channels.size() - 1); }
};

struct ConvWeights {
  int cin = 0, cout = 0;
  std::vector<float> w;  // [cout][cin][3][3]
  std::vector<float> b;  // [cout]
};

struct CnnWeights {
  CnnArch arch;
  std::vector<ConvWeights> convs;
  std::vector<float> dense1_w, dense1_b;  // [dense_units][2 * last channels]
  std::vector<float> dense2_w, dense2_b;  // [n_classes][dense_units]
};

nlohmann::json arch_to_json(const CnnArch& arch);
CnnArch arch_from_json(const nlohmann::json& j);  // throws std::invalid_argument

// Tensor names: conv<i>.weight/bias, dense1.weight/bias, dense2.weight/bias; the arch goes in
// metadata["arch"]. Reading checks every shape (ModelFileError for a bad file).
void put_cnn_weights(const CnnWeights& weights, models::TensorArchive& archive);
CnnWeights get_cnn_weights(const models::TensorArchive& archive, const std::string& file_name);

class CnnModel {
 public:
  explicit CnnModel(CnnWeights weights);
  const CnnArch& arch() const { return weights_.arch; }
  const CnnWeights& weights() const { return weights_; }
  // input: one window, row-major [n_mels][frames]. Returns the n_classes logits.
  std::vector<float> logits(const float* input) const;

 private:
  CnnWeights weights_;
};

std::vector<float> softmax(const std::vector<float>& logits);

}  // namespace startle::sound::nn
