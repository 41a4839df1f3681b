// `startle eval doa`: direction-of-arrival accuracy on real clips rendered onto NAO's array by
// the simulator from random azimuths (optionally with room reverberation and background noise).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <spdlog/spdlog.h>

#include "core/audio/audio_io.hpp"
#include "core/audio/audio_settings.hpp"
#include "core/audio/clip_dataset.hpp"
#include "core/audio/doa.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/config/config_loader.hpp"
#include "core/util/percentile.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct Options {
  std::string data;
  std::string config;
  std::vector<std::string> overrides;
  int n = 200;
  double rt60 = 0;
  double snr = std::numeric_limits<double>::infinity();
  std::uint64_t seed = 1;
  double window_ms = 0;  // 0: the configured DOA window
  double distance = 2.0;
  std::string noise = "background";
  bool json = false;
};

int run(const Options& o) {
  using namespace startle;
  using namespace startle::audio;
  if (o.n < 1) throw cli::UsageError("--n must be ≥ 1");
  if (o.noise != "background" && o.noise != "fan") throw cli::UsageError("--noise must be background or fan");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const AudioSettings settings = audio_settings_from_json(cfg.root.at("audio"));
  DoaConfig doa_cfg = settings.watcher.doa;
  if (o.window_ms > 0) doa_cfg.window_s = o.window_ms / 1000.0;
  const int rate = settings.watcher.sample_rate;
  const Doa doa(settings.mics, rate, doa_cfg);

  const auto clips = list_dataset_clips(o.data, false);
  std::vector<std::vector<float>> backgrounds;
  if (o.noise == "background" && std::isfinite(o.snr))
    for (const auto& b : list_dataset_clips(o.data, true)) backgrounds.push_back(read_audio_resampled(b.path, rate, true).channels[0]);

  std::mt19937_64 rng(o.seed);
  std::vector<std::size_t> order(clips.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  std::uniform_real_distribution<double> az_dist(-180.0, 180.0);
  std::vector<double> errors;
  int confusions = 0;
  const auto pre = static_cast<std::size_t>(0.4 * rate);
  const auto post = static_cast<std::size_t>((doa_cfg.window_s + 0.1) * rate);
  for (int t = 0; t < o.n; ++t) {
    const auto& clip = clips[order[static_cast<std::size_t>(t) % order.size()]];
    const std::vector<float> mono = read_audio_resampled(clip.path, rate, true).channels[0];
    const std::size_t onset = main_onset_sample(mono, rate);
    // Segment around the onset, zero-padded in front so there is always a pre-roll.
    std::vector<float> seg(pre, 0.0f);
    const std::size_t from = onset > pre ? onset - pre : 0;
    seg.erase(seg.begin(), seg.begin() + static_cast<long>(onset - from));
    seg.insert(seg.end(), mono.begin() + static_cast<long>(from), mono.begin() + static_cast<long>(std::min(mono.size(), onset + post)));
    RenderOptions r;
    r.azimuth_deg = az_dist(rng);
    r.distance_m = o.distance;
    r.rt60_s = o.rt60;
    r.snr_db = o.snr;
    r.seed = rng();
    if (!backgrounds.empty()) r.noise = &backgrounds[static_cast<std::size_t>(rng() % backgrounds.size())];
    AudioClip four = render_from_direction(seg, rate, settings.mics, r);
    if (settings.watcher.suppressor.enabled) {
      // As the watcher hears it: through the stream's suppressor (sample k out is sample k in).
      NoiseSuppressor suppressor(rate, 4, settings.watcher.suppressor);
      four = suppressor.push(four);
    }
    const DoaResult est = doa.estimate(four, pre);
    const double err = azimuth_error_deg(est.azimuth_deg, r.azimuth_deg);
    const double mirror = wrap_azimuth_deg(180.0 - r.azimuth_deg);
    if (azimuth_error_deg(mirror, r.azimuth_deg) >= 20 && azimuth_error_deg(est.azimuth_deg, mirror) < err) ++confusions;
    errors.push_back(err);
    spdlog::debug("{} az {:.1f} est {:.1f} err {:.1f} conf {:.2f}", clip.path.filename().string(), r.azimuth_deg, est.azimuth_deg, err, est.confidence);
  }
  // The full error distribution, human-readable, before the result line.
  std::cout << "error distribution (deg):";
  for (double q : {0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0}) std::cout << " p" << static_cast<int>(q * 100) << "=" << startle::interpolated_percentile(errors, q);
  std::cout << "\nhistogram:";
  const double edges[] = {0, 2, 5, 10, 15, 30, 60, 90, 180.1};
  for (std::size_t b = 0; b + 1 < std::size(edges); ++b)
    std::cout << " [" << edges[b] << "," << (edges[b + 1] > 180 ? 180 : edges[b + 1]) << "):"
              << std::count_if(errors.begin(), errors.end(), [&](double e) { return e >= edges[b] && e < edges[b + 1]; });
  std::cout << "\n";
  nlohmann::json result = {{"median_error_deg", startle::interpolated_percentile(errors, 0.5)},
                           {"p90_error_deg", startle::interpolated_percentile(errors, 0.9)},
                           {"front_back_confusion", static_cast<double>(confusions) / o.n},
                           {"n", o.n},
                           {"suppressor", settings.watcher.suppressor.enabled}};
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "doa", "DOA accuracy on real clips rendered from random azimuths", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--data", o->data, "sounds folder (or data root containing sounds/)")->required();
  app.add_option("--n", o->n, "number of rendered trials")->capture_default_str();
  app.add_option("--rt60", o->rt60, "room reverberation time, s (0: anechoic)")->check(CLI::Range(0.0, 2.0));
  app.add_option("--snr", o->snr, "signal-to-noise ratio, dB (default: no noise)");
  app.add_option("--seed", o->seed, "random seed")->capture_default_str();
  app.add_option("--window-ms", o->window_ms, "DOA analysis window after the onset (default: audio.doa.window_s)");
  app.add_option("--distance", o->distance, "source distance, m")->capture_default_str();
  app.add_option("--noise", o->noise, "background (the _background clips) or fan (generated)")->capture_default_str();
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
