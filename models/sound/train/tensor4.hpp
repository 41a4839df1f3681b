// The trainer's activations: a dense [n][c][h][w] array, plus the (value, gradient) view of a
// parameter block that the optimiser walks. Templated on the scalar so gradient checks run in double.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace startle::sound::train {

template <typename S>
struct Tensor4 {
  int n = 0, c = 0, h = 0, w = 0;
  std::vector<S> v;
  Tensor4() = default;
  Tensor4(int n_, int c_, int h_, int w_) : n(n_), c(c_), h(h_), w(w_), v(static_cast<std::size_t>(n_) * c_ * h_ * w_, S(0)) {}
  std::size_t sample_size() const { return static_cast<std::size_t>(c) * h * w; }
  S* sample(int i) { return v.data() + i * sample_size(); }
  const S* sample(int i) const { return v.data() + i * sample_size(); }
};

template <typename S>
struct ParamRef {
  std::string name;
  std::vector<S>* value;
  std::vector<S>* grad;
  bool decay;  // weight decay applies (weights, not biases / norm parameters)
};

}  // namespace startle::sound::train
