#include "models/sound/nn/cnn_model.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "models/sound/nn/im2col.hpp"

namespace startle::sound::nn {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapMatrix = Eigen::Map<RowMatrix>;
using ConstMapMatrix = Eigen::Map<const RowMatrix>;

void maxpool2(const std::vector<float>& x, int c, int h, int w, std::vector<float>& y) {
  const int oh = h / 2, ow = w / 2;
  y.assign(static_cast<std::size_t>(c) * oh * ow, 0.0f);
  for (int ci = 0; ci < c; ++ci)
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox) {
        const float* p = x.data() + (static_cast<std::size_t>(ci) * h + 2 * oy) * w + 2 * ox;
        y[(static_cast<std::size_t>(ci) * oh + oy) * ow + ox] = std::max(std::max(p[0], p[1]), std::max(p[w], p[w + 1]));
      }
}

}  // namespace

void CnnArch::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("sound network: " + m); };
  if (channels.empty() || channels.size() > 8) bad("1 to 8 conv blocks expected");
  for (int c : channels)
    if (c < 1 || c > 1024) bad("conv channels must be in 1..1024");
  if (n_mels < 4 || n_mels > 512) bad("n_mels must be in 4..512");
  if (frames < 4 || frames > 100000) bad("frames must be in 4..100000");
  if (pooled_mels() < 1 || pooled_frames() < 1) bad("input too small for the pooling of " + std::to_string(channels.size()) + " blocks");
  if (dense_units < 1 || dense_units > 4096) bad("dense_units must be in 1..4096");
  if (n_classes < 1 || n_classes > 1000) bad("n_classes must be in 1..1000");
  if (!(leaky_slope >= 0.0f && leaky_slope < 1.0f)) bad("leaky_slope must be in [0, 1)");
}

nlohmann::json arch_to_json(const CnnArch& a) {
  return {{"n_mels", a.n_mels}, {"frames", a.frames}, {"channels", a.channels},
          {"dense_units", a.dense_units}, {"leaky_slope", a.leaky_slope}, {"n_classes", a.n_classes}};
}

CnnArch arch_from_json(const nlohmann::json& j) {
  CnnArch a;
  try {
    a.n_mels = j.at("n_mels").get<int>();
    a.frames = j.at("frames").get<int>();
    a.channels = j.at("channels").get<std::vector<int>>();
    a.dense_units = j.at("dense_units").get<int>();
    a.leaky_slope = j.at("leaky_slope").get<float>();
    a.n_classes = j.at("n_classes").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("sound network: bad arch metadata: ") + e.what());
  }
  a.validate();
  return a;
}

void put_cnn_weights(const CnnWeights& wts, models::TensorArchive& archive) {
  archive.metadata["arch"] = arch_to_json(wts.arch);
  for (std::size_t i = 0; i < wts.convs.size(); ++i) {
    const auto& c = wts.convs[i];
    archive.put("conv" + std::to_string(i) + ".weight", {c.cout, c.cin, 3, 3}, c.w);
    archive.put("conv" + std::to_string(i) + ".bias", {c.cout}, c.b);
  }
  const std::int64_t feat = 2 * wts.arch.channels.back();
  archive.put("dense1.weight", {wts.arch.dense_units, feat}, wts.dense1_w);
  archive.put("dense1.bias", {wts.arch.dense_units}, wts.dense1_b);
  archive.put("dense2.weight", {wts.arch.n_classes, wts.arch.dense_units}, wts.dense2_w);
  archive.put("dense2.bias", {wts.arch.n_classes}, wts.dense2_b);
}

CnnWeights get_cnn_weights(const models::TensorArchive& archive, const std::string& file_name) {
  CnnWeights wts;
  if (!archive.metadata.contains("arch")) throw models::ModelFileError(file_name, "no \"arch\" in the metadata");
  try {
    wts.arch = arch_from_json(archive.metadata["arch"]);
  } catch (const std::invalid_argument& e) {
    throw models::ModelFileError(file_name, e.what());
  }
  int cin = 1;
  for (std::size_t i = 0; i < wts.arch.channels.size(); ++i) {
    ConvWeights c;
    c.cin = cin;
    c.cout = wts.arch.channels[i];
    c.w = archive.get("conv" + std::to_string(i) + ".weight", {c.cout, c.cin, 3, 3}).values;
    c.b = archive.get("conv" + std::to_string(i) + ".bias", {c.cout}).values;
    wts.convs.push_back(std::move(c));
    cin = wts.arch.channels[i];
  }
  const std::int64_t feat = 2 * wts.arch.channels.back();
  wts.dense1_w = archive.get("dense1.weight", {wts.arch.dense_units, feat}).values;
  wts.dense1_b = archive.get("dense1.bias", {wts.arch.dense_units}).values;
  wts.dense2_w = archive.get("dense2.weight", {wts.arch.n_classes, wts.arch.dense_units}).values;
  wts.dense2_b = archive.get("dense2.bias", {wts.arch.n_classes}).values;
  return wts;
}

CnnModel::CnnModel(CnnWeights weights) : weights_(std::move(weights)) {
  weights_.arch.validate();
  const auto& a = weights_.arch;
  if (weights_.convs.size() != a.channels.size()) throw std::invalid_argument("sound network: conv count differs from arch");
  int cin = 1;
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    const auto& c = weights_.convs[i];
    if (c.cin != cin || c.cout != a.channels[i] || c.w.size() != static_cast<std::size_t>(c.cout) * c.cin * 9 ||
        c.b.size() != static_cast<std::size_t>(c.cout))
      throw std::invalid_argument("sound network: conv" + std::to_string(i) + " has the wrong size");
    cin = c.cout;
  }
  if (weights_.dense1_w.size() != static_cast<std::size_t>(a.dense_units) * 2 * cin || weights_.dense1_b.size() != static_cast<std::size_t>(a.dense_units) ||
      weights_.dense2_w.size() != static_cast<std::size_t>(a.n_classes) * a.dense_units || weights_.dense2_b.size() != static_cast<std::size_t>(a.n_classes))
    throw std::invalid_argument("sound network: dense layers have the wrong size");
}

std::vector<float> CnnModel::logits(const float* input) const {
  const auto& a = weights_.arch;
  int h = a.n_mels, w = a.frames;
  std::vector<float> x(input, input + static_cast<std::size_t>(h) * w), col, y, pooled;
  for (std::size_t i = 0; i < weights_.convs.size(); ++i) {
    const auto& c = weights_.convs[i];
    const int hw = h * w;
    col.resize(static_cast<std::size_t>(c.cin) * 9 * hw);
    im2col(x.data(), c.cin, h, w, 3, col.data());
    y.resize(static_cast<std::size_t>(c.cout) * hw);
    MapMatrix out(y.data(), c.cout, hw);
    out.noalias() = ConstMapMatrix(c.w.data(), c.cout, c.cin * 9) * ConstMapMatrix(col.data(), c.cin * 9, hw);
    for (int o = 0; o < c.cout; ++o) out.row(o) = (out.row(o).array() + c.b[o]).cwiseMax(0.0f);
    if (i + 1 < weights_.convs.size()) {
      maxpool2(y, c.cout, h, w, pooled);
      h /= 2;
      w /= 2;
      x.swap(pooled);
    } else {
      x.swap(y);
    }
  }
  const int ch = a.channels.back(), hw = h * w;
  Eigen::VectorXf feat(2 * ch);
  ConstMapMatrix last(x.data(), ch, hw);
  for (int o = 0; o < ch; ++o) {
    feat[o] = last.row(o).mean();
    feat[ch + o] = last.row(o).maxCoeff();
  }
  Eigen::VectorXf hidden = ConstMapMatrix(weights_.dense1_w.data(), a.dense_units, 2 * ch) * feat +
                           Eigen::Map<const Eigen::VectorXf>(weights_.dense1_b.data(), a.dense_units);
  for (int k = 0; k < a.dense_units; ++k) hidden[k] = hidden[k] > 0 ? hidden[k] : a.leaky_slope * hidden[k];
  Eigen::VectorXf out = ConstMapMatrix(weights_.dense2_w.data(), a.n_classes, a.dense_units) * hidden +
                        Eigen::Map<const Eigen::VectorXf>(weights_.dense2_b.data(), a.n_classes);
  return std::vector<float>(out.data(), out.data() + out.size());
}

std::vector<float> softmax(const std::vector<float>& logits) {
  std::vector<float> p(logits.size());
  if (logits.empty()) return p;
  const float m = *std::max_element(logits.begin(), logits.end());
  double sum = 0;
  for (std::size_t i = 0; i < logits.size(); ++i) sum += (p[i] = std::exp(logits[i] - m));
  for (auto& v : p) v = static_cast<float>(v / sum);
  return p;
}

}  // namespace startle::sound::nn
