// Trainable-network pooling: 2x2 max-pool (floor) and global mean+max pooling to [n][2c].
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <array>

#include "models/sound/train/tensor4.hpp"

namespace startle::sound::train {

template <typename S>
using RowMatrixT = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

template <typename S>
class MaxPool2Layer {
 public:
  Tensor4<S> forward(const Tensor4<S>& x) {
    in_ = {x.n, x.c, x.h, x.w};
    Tensor4<S> y(x.n, x.c, x.h / 2, x.w / 2);
    argmax_.assign(y.v.size(), 0);
    std::size_t o = 0;
    for (int i = 0; i < x.n; ++i)
      for (int ch = 0; ch < x.c; ++ch) {
        const std::size_t base = (static_cast<std::size_t>(i) * x.c + ch) * x.h * x.w;
        for (int oy = 0; oy < y.h; ++oy)
          for (int ox = 0; ox < y.w; ++ox, ++o) {
            std::size_t best = base + static_cast<std::size_t>(2 * oy) * x.w + 2 * ox;
            for (std::size_t cand : {best + 1, best + x.w, best + x.w + 1})
              if (x.v[cand] > x.v[best]) best = cand;
            argmax_[o] = best;
            y.v[o] = x.v[best];
          }
      }
    return y;
  }
  Tensor4<S> backward(const Tensor4<S>& dy) {
    Tensor4<S> dx(in_[0], in_[1], in_[2], in_[3]);
    for (std::size_t o = 0; o < dy.v.size(); ++o) dx.v[argmax_[o]] += dy.v[o];
    return dx;
  }

 private:
  std::array<int, 4> in_{};
  std::vector<std::size_t> argmax_;
};

// Output row i: [mean over h*w of channel 0..c-1, max over h*w of channel 0..c-1].
template <typename S>
class GlobalPoolLayer {
 public:
  RowMatrixT<S> forward(const Tensor4<S>& x) {
    in_ = {x.n, x.c, x.h, x.w};
    const std::size_t hw = static_cast<std::size_t>(x.h) * x.w;
    RowMatrixT<S> y(x.n, 2 * x.c);
    argmax_.assign(static_cast<std::size_t>(x.n) * x.c, 0);
    for (int i = 0; i < x.n; ++i)
      for (int ch = 0; ch < x.c; ++ch) {
        const S* p = x.sample(i) + ch * hw;
        S s = 0;
        std::size_t best = 0;
        for (std::size_t k = 0; k < hw; ++k) {
          s += p[k];
          if (p[k] > p[best]) best = k;
        }
        y(i, ch) = s / static_cast<S>(hw);
        y(i, x.c + ch) = p[best];
        argmax_[static_cast<std::size_t>(i) * x.c + ch] = best;
      }
    return y;
  }
  Tensor4<S> backward(const RowMatrixT<S>& dy) {
    Tensor4<S> dx(in_[0], in_[1], in_[2], in_[3]);
    const std::size_t hw = static_cast<std::size_t>(dx.h) * dx.w;
    for (int i = 0; i < dx.n; ++i)
      for (int ch = 0; ch < dx.c; ++ch) {
        S* d = dx.sample(i) + ch * hw;
        const S g = dy(i, ch) / static_cast<S>(hw);
        for (std::size_t k = 0; k < hw; ++k) d[k] = g;
        d[argmax_[static_cast<std::size_t>(i) * dx.c + ch]] += dy(i, dx.c + ch);
      }
    return dx;
  }

 private:
  std::array<int, 4> in_{};
  std::vector<std::size_t> argmax_;
};

}  // namespace startle::sound::train
