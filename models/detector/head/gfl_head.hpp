// A small detection head on a frozen backbone's per-level feature maps: per level, a per-cell
// two-layer perceptron (1x1 convolutions) C -> hidden (ReLU) -> classes + 4 x (reg_max + 1),
// i.e. independent class logits and a GFL box distribution per side (NanoDet's output layout).
// Parameters are read-only here; the trainer owns the gradients (Pinocchio's Model/Data split).
#pragma once
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace startle::detector::head {

using Matrix = Eigen::MatrixXf;
using Vector = Eigen::VectorXf;

struct HeadShape {
  int channels = 128;  // backbone feature channels (every level)
  int hidden = 64;
  int classes = 2;
  int reg_max = 10;
  int levels = 3;
  std::vector<int> level_channels;  // per level, when the levels differ (else `channels`)
  int channels_of(std::size_t level) const { return level_channels.empty() ? channels : level_channels.at(level); }
  int bins() const { return reg_max + 1; }
  int outputs() const { return classes + 4 * bins(); }
};

struct LevelWeights {
  Matrix w1;  // hidden x channels
  Vector b1;  // hidden
  Matrix w2;  // outputs x hidden
  Vector b2;  // outputs
};

struct HeadWeights {
  HeadShape shape;
  std::vector<LevelWeights> levels;
  std::size_t parameter_count() const;
};

// He-initialised first layer; the class biases start at the focal-loss prior (p = 0.01), so the
// head begins by calling everything background, as RetinaNet/GFL initialise theirs.
HeadWeights init_head(const HeadShape& shape, unsigned seed);

// Forward pass of one level on features X (channels x cells): pre-activations Z1 and raw outputs
// (outputs x cells, logits before the sigmoid / softmax).
struct LevelActivations {
  Matrix z1, out;
};
void forward_level(const LevelWeights& w, const Matrix& x, LevelActivations& act);

// Gradients of one level given d loss / d out (outputs x cells), accumulated into `grad`.
void backward_level(const LevelWeights& w, const Matrix& x, const LevelActivations& act, const Matrix& d_out, LevelWeights& grad);

LevelWeights zero_like(const LevelWeights& w);

}  // namespace startle::detector::head
