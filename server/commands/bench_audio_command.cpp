// `startle bench audio`: streaming latency of the hearing front end — from the sample where a
// sound starts to the LoudSound event, with 10 ms blocks — and CPU time per second of audio.
// Real clips (if the data folder is there) inserted into fan noise + a background level,
// rendered onto the four mics; medians over trials and repeats.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "core/audio/audio_io.hpp"
#include "core/audio/audio_settings.hpp"
#include "core/audio/clip_dataset.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/watcher_replay.hpp"
#include "core/config/config_loader.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

using namespace startle::audio;

struct Options {
  std::string data;
  std::string config;
  std::vector<std::string> overrides;
  int trials = 60;
  int repeats = 3;
  double block_ms = 10;
  std::uint64_t seed = 1;
  bool json = false;
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Synthetic stand-ins when no data folder is available: decaying noise bursts (clap/knock-like).
std::vector<float> synthetic_sound(std::mt19937_64& rng, int rate) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  const double decay = std::uniform_real_distribution<double>(0.02, 0.5)(rng);
  std::vector<float> x(static_cast<std::size_t>(rate));
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.3f * g(rng) * static_cast<float>(std::exp(-static_cast<double>(i) / rate / decay));
  return x;
}

int run(const Options& o) {
  using namespace startle;
  if (o.trials < 1 || o.repeats < 1) throw cli::UsageError("--trials and --repeats must be ≥ 1");
  if (!(o.block_ms >= 1 && o.block_ms <= 500)) throw cli::UsageError("--block-ms must be in [1, 500]");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const AudioSettings settings = audio_settings_from_json(cfg.root.at("audio"));
  const int rate = settings.watcher.sample_rate;
  std::vector<DatasetClip> clips;
  std::filesystem::path data = o.data.empty() ? config::startle_home() / ".." / "shared" / "data" : std::filesystem::path(o.data);
  std::error_code ec;
  if (std::filesystem::exists(data, ec)) clips = list_dataset_clips(data, false);
  else if (!o.data.empty()) throw audio::AudioError(o.data + ": not found");
  std::cout << (clips.empty() ? "no data folder: synthetic bursts" : "clips from " + data.string()) << "\n";

  const double background_dbfs = -60, loud_db = 15;
  const auto block = static_cast<std::size_t>(o.block_ms / 1000.0 * rate);
  std::vector<double> latencies_ms, cpu_ratios;
  int missed = 0;
  for (int rep = 0; rep < o.repeats; ++rep) {
    std::mt19937_64 rng(o.seed + static_cast<std::uint64_t>(rep));
    double cpu = 0, audio_s = 0;
    for (int t = 0; t < o.trials; ++t) {
      std::vector<float> x = clips.empty() ? synthetic_sound(rng, rate)
                                           : read_audio_resampled(clips[rng() % clips.size()].path, rate, true).channels[0];
      double peak = -300;
      for (std::size_t s = 0; s + 80 <= x.size(); s += 80) {
        double p = 0;
        for (std::size_t i = s; i < s + 80; ++i) p += double(x[i]) * x[i];
        peak = std::max(peak, 10 * std::log10(p / 80 + 1e-20));
      }
      const double gain = std::pow(10.0, (background_dbfs + std::uniform_real_distribution<double>(20, 40)(rng) - peak) / 20.0);
      for (auto& v : x) v = static_cast<float>(v * gain);
      const std::size_t truth = loud_onset_sample(x, rate, background_dbfs, loud_db);
      // Onsets land anywhere inside a block, as they would on the robot.
      const std::size_t lead = static_cast<std::size_t>(1.5 * rate) + rng() % block;
      std::vector<float> mono(lead, 0.0f);
      mono.insert(mono.end(), x.begin(), x.end());
      RenderOptions r;
      r.azimuth_deg = std::uniform_real_distribution<double>(-180, 180)(rng);
      r.noise_dbfs = background_dbfs;
      r.seed = rng();
      const AudioClip stream = render_from_direction(mono, rate, settings.mics, r);
      SoundWatcher watcher(settings.watcher, settings.mics);
      const ReplayResult res = replay_through_watcher(watcher, stream, block);
      cpu += res.cpu_s;
      audio_s += stream.duration_s();
      bool found = false;
      for (const auto& ev : res.events)
        if (std::holds_alternative<LoudSound>(ev.event) && ev.emitted_at_sample > lead) {
          const double data_latency = (static_cast<double>(ev.emitted_at_sample) - static_cast<double>(lead + truth)) / rate;
          latencies_ms.push_back(1000.0 * (data_latency + ev.push_wall_s));
          found = true;
          break;
        }
      if (!found) ++missed;
    }
    cpu_ratios.push_back(cpu / audio_s);
  }
  std::vector<double> sorted = latencies_ms;
  std::sort(sorted.begin(), sorted.end());
  if (!sorted.empty())
    std::cout << "latency ms: p10=" << sorted[sorted.size() / 10] << " p50=" << median(latencies_ms) << " p90=" << sorted[sorted.size() * 9 / 10]
              << " max=" << sorted.back() << "; missed " << missed << " of " << o.trials * o.repeats << "\n";
  nlohmann::json result = {{"latency_ms_median", median(latencies_ms)}, {"cpu_s_per_audio_s", median(cpu_ratios)}};
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"bench", "audio", "Onset-to-LoudSound latency (10 ms blocks) and CPU per audio second", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--data", o->data, "sounds folder (default: ../shared/data next to startle's home; synthetic if absent)");
  app.add_option("--trials", o->trials, "sounds per repeat")->capture_default_str();
  app.add_option("--repeats", o->repeats, "repeats (CPU: median over them)")->capture_default_str();
  app.add_option("--block-ms", o->block_ms, "block size of the stream")->capture_default_str();
  app.add_option("--seed", o->seed, "random seed")->capture_default_str();
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
