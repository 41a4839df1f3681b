// Adam with decoupled weight decay (AdamW) over a network's parameter blocks.
#pragma once
#include <cmath>

#include "models/sound/train/tensor4.hpp"

namespace startle::sound::train {

struct AdamOptions {
  double lr = 1e-3;  // the paper's learning rate
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  double weight_decay = 1e-4;
};

template <typename S>
class Adam {
 public:
  Adam(std::vector<ParamRef<S>> params, AdamOptions o) : params_(std::move(params)), o_(o) {
    for (auto& p : params_) {
      m_.emplace_back(p.value->size(), 0.0);
      v_.emplace_back(p.value->size(), 0.0);
    }
  }
  void step(double lr) {
    ++t_;
    const double c1 = 1 - std::pow(o_.beta1, t_), c2 = 1 - std::pow(o_.beta2, t_);
    for (std::size_t i = 0; i < params_.size(); ++i) {
      auto& val = *params_[i].value;
      const auto& g = *params_[i].grad;
      for (std::size_t k = 0; k < val.size(); ++k) {
        m_[i][k] = o_.beta1 * m_[i][k] + (1 - o_.beta1) * g[k];
        v_[i][k] = o_.beta2 * v_[i][k] + (1 - o_.beta2) * g[k] * g[k];
        double upd = (m_[i][k] / c1) / (std::sqrt(v_[i][k] / c2) + o_.eps);
        if (params_[i].decay) upd += o_.weight_decay * val[k];
        val[k] = static_cast<S>(val[k] - lr * upd);
      }
    }
  }

 private:
  std::vector<ParamRef<S>> params_;
  AdamOptions o_;
  std::vector<std::vector<double>> m_, v_;
  int t_ = 0;
};

}  // namespace startle::sound::train
