#include "models/sound/onnx/onnx_export.hpp"

#include <fstream>
#include <stdexcept>

#include "models/common/onnx/graph_builder.hpp"

namespace startle::sound::onnx {

using startle::onnx::Attr;
using startle::onnx::GraphBuilder;

std::string onnx_model_bytes(const nn::CnnWeights& w) {
  w.arch.validate();
  GraphBuilder g("startle_sound_cnn");
  std::string x = "logmel";
  for (std::size_t i = 0; i < w.convs.size(); ++i) {
    const auto& c = w.convs[i];
    const std::string p = "conv" + std::to_string(i);
    g.initializer(p + ".weight", {c.cout, c.cin, 3, 3}, c.w);
    g.initializer(p + ".bias", {c.cout}, c.b);
    g.node("Conv", {x, p + ".weight", p + ".bias"}, p, {Attr::of_ints("kernel_shape", {3, 3}), Attr::of_ints("pads", {1, 1, 1, 1})});
    g.node("Relu", {p}, p + "_relu");
    x = p + "_relu";
    if (i + 1 < w.convs.size()) {
      g.node("MaxPool", {x}, p + "_pool", {Attr::of_ints("kernel_shape", {2, 2}), Attr::of_ints("strides", {2, 2})});
      x = p + "_pool";
    }
  }
  g.node("GlobalAveragePool", {x}, "gap");
  g.node("GlobalMaxPool", {x}, "gmp");
  g.node("Concat", {"gap", "gmp"}, "pooled", {Attr::of_int("axis", 1)});
  g.node("Flatten", {"pooled"}, "features", {Attr::of_int("axis", 1)});
  const std::int64_t feat = 2 * w.arch.channels.back();
  g.initializer("dense1.weight", {w.arch.dense_units, feat}, w.dense1_w);
  g.initializer("dense1.bias", {w.arch.dense_units}, w.dense1_b);
  g.node("Gemm", {"features", "dense1.weight", "dense1.bias"}, "dense1", {Attr::of_int("transB", 1)});
  g.node("LeakyRelu", {"dense1"}, "dense1_act", {Attr::of_float("alpha", w.arch.leaky_slope)});
  g.initializer("dense2.weight", {w.arch.n_classes, w.arch.dense_units}, w.dense2_w);
  g.initializer("dense2.bias", {w.arch.n_classes}, w.dense2_b);
  g.node("Gemm", {"dense1_act", "dense2.weight", "dense2.bias"}, "logits", {Attr::of_int("transB", 1)});
  g.node("Softmax", {"logits"}, "probabilities", {Attr::of_int("axis", 1)});
  g.input("logmel", {1, 1, w.arch.n_mels, w.arch.frames});
  g.output("probabilities", {1, w.arch.n_classes});

  return startle::onnx::model_bytes(g, 13);
}

void export_onnx(const BuiltinSoundClassifier& model, const std::filesystem::path& sidecar_json) {
  auto onnx_file = sidecar_json;
  onnx_file.replace_extension(".onnx");
  if (sidecar_json.has_parent_path()) std::filesystem::create_directories(sidecar_json.parent_path());
  {
    std::ofstream out(onnx_file, std::ios::binary);
    const std::string bytes = onnx_model_bytes(model.model().weights());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error(onnx_file.string() + ": cannot write");
  }
  const auto& a = model.model().arch();
  nlohmann::json sidecar{{"format", "startle-sound-onnx/1"},
                         {"onnx", onnx_file.filename().string()},
                         {"classes", model.class_names()},
                         {"frontend", frontend_to_json(model.frontend())},
                         {"input", {{"name", "logmel"}, {"layout", "nchw"}, {"height", a.n_mels}, {"width", a.frames}, {"channels", 1},
                                    {"freq_axis", "low_first"}, {"scale", 1.0}, {"offset", 0.0}}},
                         {"output", "probabilities"}};
  std::ofstream out(sidecar_json);
  out << sidecar.dump(2) << "\n";
  if (!out) throw std::runtime_error(sidecar_json.string() + ": cannot write");
}

}  // namespace startle::sound::onnx
