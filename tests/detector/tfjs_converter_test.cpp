// startle's TF.js -> ONNX converter on tiny hand-made graphs: a Conv2D (float16 weights, NHWC
// between layout transposes) + bias + LeakyReLU checked against a direct convolution, and a
// graph with an op it does not know, which must fail with a message naming it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/dnn.hpp>

#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path converter() { return startle::test::source_dir() / "models" / "detector" / "nanodet" / "tfjs_to_onnx.py"; }

std::string python_with_onnx() {
  for (const char* p : {"/usr/bin/python3", "python3"})
    if (std::system((std::string(p) + " -c 'import onnx, numpy' >/dev/null 2>&1").c_str()) == 0) return p;
  return "";
}

json node(const std::string& name, const std::string& op, std::vector<std::string> inputs, json attr = json::object()) {
  return {{"name", name}, {"op", op}, {"input", inputs}, {"attr", attr}};
}

// Conv: input 1x2x5x5 (NCHW) -> NHWC -> 3x3 VALID conv to 1 channel (+ bias) -> NCHW -> LeakyReLU.
struct TinyGraph {
  std::vector<float> filter;  // HWIO 3x3x2x1, multiples of 1/8 (exact in float16)
  float bias = 0.25f;
};

void write_graph(const fs::path& dir, const TinyGraph& g, const std::string& activation) {
  json nodes = json::array();
  nodes.push_back({{"name", "x"}, {"op", "Placeholder"}, {"attr", {{"dtype", {{"type", "DT_FLOAT"}}},
                   {"shape", {{"shape", {{"dim", {{{"size", "1"}}, {{"size", "2"}}, {{"size", "5"}}, {{"size", "5"}}}}}}}}}}});
  for (const char* c : {"perm_in", "perm_out", "filter", "bias"}) nodes.push_back(node(c, "Const", {}));
  nodes.push_back(node("to_nhwc", "Transpose", {"x", "perm_in"}));
  nodes.push_back(node("conv", "Conv2D", {"to_nhwc", "filter"},
                       {{"padding", {{"s", "VkFMSUQ="}}}, {"data_format", {{"s", "TkhXQw=="}}},
                        {"strides", {{"list", {{"i", {"1", "1", "1", "1"}}}}}}}));
  nodes.push_back(node("biased", "AddV2", {"conv", "bias"}));
  nodes.push_back(node("to_nchw", "Transpose", {"biased", "perm_out"}));
  nodes.push_back(node("act", activation, {"to_nchw"}, {{"alpha", {{"f", 0.1}}}}));
  nodes.push_back(node("Identity", "Identity", {"act"}));
  json manifest = json::array({json{{"paths", {"w.bin"}},
                                    {"weights", {{{"name", "perm_in"}, {"shape", {4}}, {"dtype", "int32"}},
                                                 {{"name", "perm_out"}, {"shape", {4}}, {"dtype", "int32"}},
                                                 {{"name", "filter"}, {"shape", {3, 3, 2, 1}}, {"dtype", "float32"},
                                                  {"quantization", {{"dtype", "float16"}, {"original_dtype", "float32"}}}},
                                                 {{"name", "bias"}, {"shape", {1}}, {"dtype", "float32"}}}}}});
  json model = {{"format", "graph-model"},
                {"modelTopology", {{"node", nodes}}},
                {"signature", {{"outputs", {{"Identity:0", {{"name", "Identity:0"}}}}}}},
                {"weightsManifest", manifest}};
  std::ofstream(dir / "model.json") << model.dump();
  std::ofstream bin(dir / "w.bin", std::ios::binary);
  const std::int32_t perm_in[] = {0, 2, 3, 1}, perm_out[] = {0, 3, 1, 2};
  bin.write(reinterpret_cast<const char*>(perm_in), sizeof perm_in);
  bin.write(reinterpret_cast<const char*>(perm_out), sizeof perm_out);
  for (float f : g.filter) {
    const cv::float16_t h(f);
    const std::uint16_t bits = h.bits();
    bin.write(reinterpret_cast<const char*>(&bits), 2);
  }
  bin.write(reinterpret_cast<const char*>(&g.bias), 4);
}

}  // namespace

TEST(TfjsConverter, ConvBiasLeakyReluMatchesDirectComputation) {
  const auto python = python_with_onnx();
  if (python.empty()) GTEST_SKIP() << "no python3 with onnx+numpy (the setup step installs python3-onnx)";
  const auto dir = startle::test::scratch_dir("tfjs-conv");
  TinyGraph g;
  for (int i = 0; i < 18; ++i) g.filter.push_back(static_cast<float>((i * 5) % 11 - 5) / 8.f);
  write_graph(dir, g, "LeakyRelu");
  const std::string cmd = python + " " + startle::test::shell_quote(converter().string()) + " " +
                          startle::test::shell_quote((dir / "model.json").string()) + " " +
                          startle::test::shell_quote((dir / "model.onnx").string()) + " >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);

  cv::dnn::Net net = cv::dnn::readNetFromONNX((dir / "model.onnx").string());
  const int sizes[] = {1, 2, 5, 5};
  cv::Mat x(4, sizes, CV_32F);
  float* xp = x.ptr<float>();
  for (int i = 0; i < 50; ++i) xp[i] = static_cast<float>((i * 7) % 13) / 4.f - 1.5f;
  net.setInput(x);
  const cv::Mat y = net.forward();
  ASSERT_EQ(y.total(), 9u);
  for (int oy = 0; oy < 3; ++oy)
    for (int ox = 0; ox < 3; ++ox) {
      double acc = g.bias;
      for (int ky = 0; ky < 3; ++ky)
        for (int kx = 0; kx < 3; ++kx)
          for (int c = 0; c < 2; ++c) acc += g.filter[static_cast<std::size_t>((ky * 3 + kx) * 2 + c)] * xp[(c * 5 + oy + ky) * 5 + ox + kx];
      const double want = acc > 0 ? acc : 0.1 * acc;
      EXPECT_NEAR(y.ptr<float>()[oy * 3 + ox], want, 1e-5) << oy << "," << ox;
    }
}

TEST(TfjsConverter, UnknownOpFailsNamingIt) {
  const auto python = python_with_onnx();
  if (python.empty()) GTEST_SKIP() << "no python3 with onnx+numpy (the setup step installs python3-onnx)";
  const auto dir = startle::test::scratch_dir("tfjs-unknown");
  TinyGraph g;
  g.filter.assign(18, 0.5f);
  write_graph(dir, g, "Softplus");
  const auto err = dir / "err.txt";
  const std::string cmd = python + " " + startle::test::shell_quote(converter().string()) + " " +
                          startle::test::shell_quote((dir / "model.json").string()) + " " +
                          startle::test::shell_quote((dir / "model.onnx").string()) + " 2>" + startle::test::shell_quote(err.string());
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("unsupported TF.js op 'Softplus' (node 'act')"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "model.onnx"));
  // Truncated weights are an error too.
  fs::resize_file(dir / "w.bin", 10);
  EXPECT_NE(std::system(cmd.c_str()), 0);
}
