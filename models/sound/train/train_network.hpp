// The trainable version of the built-in sound network (see nn/cnn_model.hpp for the layout):
// conv -> batch norm -> ReLU (-> 2x2 max-pool) blocks, global mean+max pool, dense -> LeakyReLU
// -> dropout -> dense. `to_inference()` folds each batch norm into its conv for the forward-only model.
#pragma once
#include <memory>
#include <random>

#include "models/sound/nn/cnn_model.hpp"
#include "models/sound/train/activation_layers.hpp"
#include "models/sound/train/batch_norm_layer.hpp"
#include "models/sound/train/conv_layer.hpp"
#include "models/sound/train/dense_layer.hpp"
#include "models/sound/train/pool_layers.hpp"

namespace startle::sound::train {

template <typename S>
class TrainNetwork {
 public:
  TrainNetwork(const nn::CnnArch& arch, double dropout, std::uint64_t seed)
      : arch_(arch), rng_(static_cast<std::mt19937::result_type>(seed)), leaky_(static_cast<S>(arch.leaky_slope)), dropout_(dropout) {
    arch_.validate();
    int cin = 1;
    for (int c : arch_.channels) {
      blocks_.push_back(std::make_unique<Block>(cin, c, rng_));
      cin = c;
    }
    dense1_ = std::make_unique<DenseLayer<S>>(2 * cin, arch_.dense_units, rng_);
    dense2_ = std::make_unique<DenseLayer<S>>(arch_.dense_units, arch_.n_classes, rng_, 1.0);
  }

  // x: [n][1][n_mels][frames]; returns [n][n_classes] logits.
  RowMatrixT<S> forward(const Tensor4<S>& x, bool training) {
    Tensor4<S> h = x;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      auto& b = *blocks_[i];
      h = b.relu.forward(b.bn.forward(b.conv.forward(h), training));
      if (i + 1 < blocks_.size()) h = b.pool.forward(h);
    }
    RowMatrixT<S> f = gpool_.forward(h);
    return dense2_->forward(dropout_.forward(leaky_.forward(dense1_->forward(f)), training, rng_));
  }

  void backward(const RowMatrixT<S>& dlogits) {
    RowMatrixT<S> g = dense1_->backward(leaky_.backward(dropout_.backward(dense2_->backward(dlogits))));
    Tensor4<S> d = gpool_.backward(g);
    for (std::size_t i = blocks_.size(); i-- > 0;) {
      auto& b = *blocks_[i];
      if (i + 1 < blocks_.size()) d = b.pool.backward(d);
      d = b.conv.backward(b.bn.backward(b.relu.backward(d)));
    }
  }

  std::vector<ParamRef<S>> params() {
    std::vector<ParamRef<S>> out;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      blocks_[i]->conv.params(out, "conv" + std::to_string(i));
      blocks_[i]->bn.params(out, "bn" + std::to_string(i));
    }
    dense1_->params(out, "dense1");
    dense2_->params(out, "dense2");
    return out;
  }

  void zero_grad() {
    for (auto& p : params()) std::fill(p.grad->begin(), p.grad->end(), S(0));
  }

  // Running batch-norm statistics are state, not parameters; early stopping snapshots them too.
  std::vector<std::vector<S>*> state() {
    std::vector<std::vector<S>*> out;
    for (auto& p : params()) out.push_back(p.value);
    for (auto& b : blocks_) {
      out.push_back(&b->bn.running_mean());
      out.push_back(&b->bn.running_var());
    }
    return out;
  }

  nn::CnnWeights to_inference() const {
    nn::CnnWeights w;
    w.arch = arch_;
    for (const auto& b : blocks_) {
      nn::ConvWeights c;
      c.cin = b->conv.cin();
      c.cout = b->conv.cout();
      const std::size_t per_out = static_cast<std::size_t>(c.cin) * 9;
      c.w.resize(per_out * c.cout);
      c.b.resize(c.cout);
      for (int o = 0; o < c.cout; ++o) {
        const double scale = b->bn.gamma()[o] / std::sqrt(static_cast<double>(b->bn.running_var()[o]) + b->bn.eps());
        for (std::size_t k = 0; k < per_out; ++k) c.w[o * per_out + k] = static_cast<float>(b->conv.weight()[o * per_out + k] * scale);
        c.b[o] = static_cast<float>((b->conv.bias()[o] - b->bn.running_mean()[o]) * scale + b->bn.beta()[o]);
      }
      w.convs.push_back(std::move(c));
    }
    auto to_float = [](const std::vector<S>& v) { return std::vector<float>(v.begin(), v.end()); };
    w.dense1_w = to_float(dense1_->weight());
    w.dense1_b = to_float(dense1_->bias());
    w.dense2_w = to_float(dense2_->weight());
    w.dense2_b = to_float(dense2_->bias());
    return w;
  }

  const nn::CnnArch& arch() const { return arch_; }
  std::mt19937& rng() { return rng_; }

 private:
  struct Block {
    Block(int cin, int cout, std::mt19937& rng) : conv(cin, cout, rng), bn(cout) {}
    ConvLayer<S> conv;
    BatchNormLayer<S> bn;
    ReluLayer<S> relu;
    MaxPool2Layer<S> pool;
  };
  nn::CnnArch arch_;
  std::mt19937 rng_;
  std::vector<std::unique_ptr<Block>> blocks_;
  GlobalPoolLayer<S> gpool_;
  std::unique_ptr<DenseLayer<S>> dense1_, dense2_;
  LeakyReluLayer<S> leaky_;
  DropoutLayer<S> dropout_;
};

}  // namespace startle::sound::train
