// `startle bench sound`: milliseconds to classify one clip (default 5 s) with a loaded model,
// median over repeated runs on the calling thread (features + network + pooling). The headline
// number is the thread's CPU time (what one core spends, unaffected by other processes on a shared
// machine); the wall-clock median is reported next to it.
#include <algorithm>
#include <chrono>
#include <memory>
#include <random>
#include <ctime>
#include <opencv2/core/utility.hpp>

#include "core/audio/audio_io.hpp"
#include "models/sound/sound_classifier.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct BenchSoundOptions {
  std::string model, clip, config;
  std::vector<std::string> overrides;
  double seconds = 5.0;
  int repeats = 50;
  bool json = false;
};

int run(const BenchSoundOptions& o) {
  using namespace startle;
  // Without --model: the classifier the product runs (sound.model of the config).
  const auto model_file = o.model.empty() ? std::filesystem::path(cli::load_command_config(o.config, o.overrides).at("sound.model").get<std::string>())
                                          : std::filesystem::path(o.model);
  const auto model = sound::load_sound_classifier(model_file);
  audio::AudioClip clip;
  if (!o.clip.empty()) {
    clip = audio::read_audio(o.clip);
  } else {
    // Noise bursts over a quiet floor: the cost does not depend on the content, only the length.
    std::mt19937 rng(1);
    std::normal_distribution<float> nd;
    clip.sample_rate = 16000;
    clip.channels.assign(1, std::vector<float>(static_cast<std::size_t>(o.seconds * clip.sample_rate)));
    for (std::size_t i = 0; i < clip.channels[0].size(); ++i) clip.channels[0][i] = ((i / 4000) % 3 == 0 ? 0.3f : 0.01f) * nd(rng);
  }
  // One core: OpenCV DNN (both back ends) would otherwise spread a window over its thread pool,
  // whose time the calling thread's CPU clock does not see.
  cv::setNumThreads(1);
  model->classify(clip);  // warm-up (FFT plans, allocations)
  auto thread_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
  };
  std::vector<double> cpu, wall;
  for (int i = 0; i < o.repeats; ++i) {
    const double c0 = thread_ms();
    const auto t0 = std::chrono::steady_clock::now();
    const auto p = model->classify(clip);
    wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpu.push_back(thread_ms() - c0);
    if (p.empty()) throw std::runtime_error("classifier returned no probabilities");
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  cli::print_result({{"ms_per_clip_median", median(cpu)}, {"cpu_ms_min", *std::min_element(cpu.begin(), cpu.end())},
                     {"wall_ms_median", median(wall)}, {"wall_ms_min", *std::min_element(wall.begin(), wall.end())}, {"repeats", o.repeats},
                     {"clip_seconds", clip.duration_s()}, {"model", model_file.string()}},
                    o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"bench", "sound", "Time the sound classifier on one clip", [](CLI::App& app) {
  auto o = std::make_shared<BenchSoundOptions>();
  app.add_option("--model", o->model, "model file (default: sound.model of the config)");
  startle::cli::add_config_options(app, o->config, o->overrides);
  app.add_option("--clip", o->clip, "audio file to classify (default: a generated clip of --seconds)")->check(CLI::ExistingFile);
  app.add_option("--seconds", o->seconds, "length of the generated clip")->check(CLI::Range(0.01, 600.0));
  app.add_option("--repeats", o->repeats, "timed runs")->check(CLI::Range(1, 100000));
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
