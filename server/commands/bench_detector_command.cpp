// `startle bench detector [--model SIDECAR.json | --config F --set K=V] [--json]`: median milliseconds per image of the
// whole detect() call (preprocess, forward, decode, NMS) after warm-up runs.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <spdlog/spdlog.h>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/config/config_loader.hpp"
#include "models/detector/opencv_detector.hpp"
#include "core/util/logging.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/detector_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct BenchOptions {
  startle::cli::DetectorModelOptions model;
  std::string image, config;
  std::vector<std::string> overrides;
  int runs = 20, warmup = 3;
  bool json = false;
};

int run_bench(const BenchOptions& o) {
  using namespace startle;
  setup_logging("info", "");  // logs to stderr: stdout ends with the result
  // Without --model: the detector the product runs (detector.model of the config).
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const auto spec = cli::resolve_detector_options(o.model, cfg.at("detector.model").get<std::string>());
  cv::Mat image;
  std::string image_path = o.image;
  if (image_path.empty() && std::filesystem::exists("/usr/share/darknet/data/dog.jpg")) image_path = "/usr/share/darknet/data/dog.jpg";
  if (!image_path.empty()) {
    image = cv::imread(image_path, cv::IMREAD_COLOR);
    if (image.empty()) throw std::runtime_error("cannot read image " + image_path);
  } else {  // a camera-sized synthetic scene when no photo is installed
    image = cv::Mat(480, 640, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::GaussianBlur(image, image, {0, 0}, 5);
  }
  const auto det = detector::make_detector(spec);
  for (int i = 0; i < o.warmup; ++i) det->detect(image);
  // Wall time is what the robot waits; process CPU time (all threads) is logged too because it
  // does not depend on how busy a shared machine is.
  std::vector<double> ms, cpu_ms;
  for (int i = 0; i < o.runs; ++i) {
    const std::clock_t c0 = std::clock();
    const auto t0 = std::chrono::steady_clock::now();
    det->detect(image);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpu_ms.push_back(1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
  };
  const double med = median(ms);
  spdlog::info("bench detector {}: {} runs after {} warm-up, wall ms/image median {:.2f}, process CPU ms/image median {:.2f}",
               spec.model.string(), o.runs, o.warmup, med, median(cpu_ms));
  cli::print_result({{"ms_per_image_median", med}}, o.json);
  return 0;
}

const startle::cli::CommandRegistration registration{
    {"bench", "detector", "Median ms/image of a detector (default: the offline NanoDet)",
     [](CLI::App& app) {
       auto o = std::make_shared<BenchOptions>();
       startle::cli::add_detector_model_options(
           app, o->model, "detector sidecar .json (default: detector.model of the config) or bare model file", false);
       startle::cli::add_config_options(app, o->config, o->overrides);
       app.add_option("--image", o->image, "image to run on (default: darknet's dog.jpg)");
       app.add_option("--runs", o->runs, "timed runs (median reported)")->check(CLI::Range(1, 100000));
       app.add_option("--warmup", o->warmup, "untimed warm-up runs")->check(CLI::Range(0, 1000));
       startle::cli::add_json_flag(app, o->json);
       return [o] { return run_bench(*o); };
     }}};

}  // namespace
