// `startle eval onset`: onset detection on the real clips inserted into a realistic background
// (a recorded background loop at speech level + fan noise), streamed through SoundWatcher in
// 10 ms blocks; false alarms on the `_background` recordings looped for ten minutes.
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
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/watcher_replay.hpp"
#include "core/config/config_loader.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

using namespace startle::audio;

struct Options {
  std::string data;
  std::string config;
  std::vector<std::string> overrides;
  std::uint64_t seed = 1;
  double background_dbfs = -60;  // ≈ 60 dB SPL (speech level) for a −26 dBFS@94 dB SPL mic
  double fan_dbfs = -70;
  double min_rise_db = 20, max_rise_db = 40;  // clip peak above the background
  double minutes = 10;                         // of looped background for false alarms
  double tolerance_ms = 10;
  double loud_db = 15;  // truth: first 5 ms frame this far above the background is "loud"
  double rt60 = 0;
  bool json = false;
};

std::vector<double> frame_levels(const std::vector<float>& x, std::size_t frame) {
  std::vector<double> l;
  for (std::size_t s = 0; s + frame <= x.size(); s += frame) {
    double p = 0;
    for (std::size_t i = s; i < s + frame; ++i) p += double(x[i]) * x[i];
    l.push_back(10 * std::log10(p / static_cast<double>(frame) + 1e-20));
  }
  return l;
}

// The recorded part of a background file (they are padded with digital silence).
std::vector<float> active_part(const std::vector<float>& x, int rate) {
  const auto frame = static_cast<std::size_t>(rate / 200);
  const auto l = frame_levels(x, frame);
  if (l.empty()) return x;
  const double peak = *std::max_element(l.begin(), l.end());
  std::size_t a = 0, b = l.size();
  while (a < l.size() && l[a] < peak - 60) ++a;
  while (b > a && l[b - 1] < peak - 60) --b;
  return std::vector<float>(x.begin() + static_cast<long>(a * frame), x.begin() + static_cast<long>(b * frame));
}

void scale_to_dbfs(std::vector<float>& x, double dbfs) {
  const double g = std::pow(10.0, (dbfs - rms_dbfs(x)) / 20.0);
  for (auto& v : x) v = static_cast<float>(v * g);
}

std::vector<float> loop_to(const std::vector<float>& x, std::size_t n, std::size_t start, int rate) {
  // Crossfaded loop (no splice clicks), same as the simulator's background handling.
  const std::size_t fade = std::min<std::size_t>(x.size() / 4, static_cast<std::size_t>(rate / 50));
  const std::size_t period = x.size() - fade;
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t p = (start + i) % period;
    float v = x[p];
    if (p < fade) {
      const double w = 0.5 - 0.5 * std::cos(3.14159265358979 * (static_cast<double>(p) + 0.5) / static_cast<double>(fade));
      v = static_cast<float>(w * x[p] + (1 - w) * x[period + p]);
    }
    out[i] = v;
  }
  return out;
}

// Renders a long mono signal in overlapping chunks (the simulator's FFT size is bounded).
AudioClip render_long(const std::vector<float>& mono, int rate, const MicArray& mics, RenderOptions o) {
  const std::size_t chunk = static_cast<std::size_t>(rate) * 30, overlap = 256;
  AudioClip out;
  out.sample_rate = rate;
  out.channels.assign(4, {});
  for (std::size_t s = 0; s < mono.size(); s += chunk) {
    const std::size_t from = s >= overlap ? s - overlap : 0;
    const std::size_t to = std::min(mono.size(), s + chunk);
    std::vector<float> piece(mono.begin() + static_cast<long>(from), mono.begin() + static_cast<long>(to));
    o.seed += 1;
    const AudioClip r = render_from_direction(piece, rate, mics, o);
    for (std::size_t c = 0; c < 4; ++c) out.channels[c].insert(out.channels[c].end(), r.channels[c].begin() + static_cast<long>(s - from), r.channels[c].end());
  }
  return out;
}

void add_into(AudioClip& a, const AudioClip& b) {
  for (std::size_t c = 0; c < 4; ++c)
    for (std::size_t i = 0; i < a.frames(); ++i) a.channels[c][i] = std::clamp(a.channels[c][i] + b.channels[c][i], -1.0f, 1.0f);
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

int run(const Options& o) {
  using namespace startle;
  if (!(o.min_rise_db > 0 && o.max_rise_db >= o.min_rise_db)) throw cli::UsageError("need 0 < --min-rise ≤ --max-rise");
  if (!(o.minutes > 0 && o.minutes <= 600)) throw cli::UsageError("--minutes must be in (0, 600]");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const AudioSettings settings = audio_settings_from_json(cfg.root.at("audio"));
  const int rate = settings.watcher.sample_rate;
  const auto clips = list_dataset_clips(o.data, false);
  std::vector<std::vector<float>> backgrounds;
  for (const auto& b : list_dataset_clips(o.data, true)) {
    auto x = active_part(read_audio_resampled(b.path, rate, true).channels[0], rate);
    if (x.size() < static_cast<std::size_t>(rate / 10)) continue;
    scale_to_dbfs(x, o.background_dbfs);
    backgrounds.push_back(std::move(x));
  }
  if (backgrounds.empty()) throw audio::AudioError("no usable background recordings");

  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> az(-180, 180), rise(o.min_rise_db, o.max_rise_db);
  const auto lead = static_cast<std::size_t>(3.0 * rate), tail = static_cast<std::size_t>(0.5 * rate);
  int hits = 0, detected = 0, false_alarms = 0;
  double background_s = 0;
  std::vector<double> errors_ms;
  for (const auto& clip : clips) {
    std::vector<float> x = read_audio_resampled(clip.path, rate, true).channels[0];
    const auto levels = frame_levels(x, static_cast<std::size_t>(rate / 200));
    if (levels.empty()) continue;
    const double peak = *std::max_element(levels.begin(), levels.end());
    const double gain = std::pow(10.0, (o.background_dbfs + rise(rng) - peak) / 20.0);
    for (auto& v : x) v = static_cast<float>(v * gain);
    // Truth, from the clean sound alone (see loud_onset_sample).
    const std::size_t truth_idx = loud_onset_sample(x, rate, o.background_dbfs, o.loud_db);
    if (truth_idx >= x.size()) continue;  // cannot happen with min_rise > loud_db
    std::vector<float> mono(lead, 0.0f);
    mono.insert(mono.end(), x.begin(), x.end());
    mono.resize(mono.size() + tail, 0.0f);
    RenderOptions r;
    r.azimuth_deg = az(rng);
    r.rt60_s = o.rt60;
    r.noise_dbfs = o.fan_dbfs;
    r.seed = rng();
    AudioClip stream = render_from_direction(mono, rate, settings.mics, r);
    RenderOptions rb;
    rb.azimuth_deg = az(rng);
    rb.rt60_s = o.rt60;
    const auto& bg = backgrounds[rng() % backgrounds.size()];
    add_into(stream, render_from_direction(loop_to(bg, mono.size(), rng() % bg.size(), rate), rate, settings.mics, rb));

    SoundWatcher watcher(settings.watcher, settings.mics);
    const auto replay = replay_through_watcher(watcher, stream, static_cast<std::size_t>(rate / 100));
    const double insert_s = static_cast<double>(lead) / rate;
    const double truth_s = static_cast<double>(lead + truth_idx) / rate;
    bool first = true;
    for (const auto& ev : replay.events) {
      const auto* l = std::get_if<LoudSound>(&ev.event);
      if (!l) continue;
      if (l->t0_s < insert_s - 0.05) {
        ++false_alarms;
        continue;
      }
      if (!first) continue;
      first = false;
      ++detected;
      const double err = (l->t0_s - truth_s) * 1000.0;
      errors_ms.push_back(err);
      if (std::abs(err) <= o.tolerance_ms) ++hits;
      else spdlog::info("{}: onset error {:.1f} ms (truth {:.3f} s into the clip)", clip.path.filename().string(), err, truth_s - insert_s);
    }
    if (first) spdlog::info("{}: not detected", clip.path.filename().string());
    background_s += insert_s - 0.05;
  }

  // Ten minutes of the background recordings looped at the same level.
  const double per_bg_s = o.minutes * 60.0 / static_cast<double>(backgrounds.size());
  for (const auto& bg : backgrounds) {
    const auto n = static_cast<std::size_t>(per_bg_s * rate);
    RenderOptions rb;
    rb.azimuth_deg = az(rng);
    rb.rt60_s = o.rt60;
    AudioClip stream = render_long(loop_to(bg, n, 0, rate), rate, settings.mics, rb);
    RenderOptions rf;
    rf.noise_dbfs = o.fan_dbfs;
    rf.seed = rng();
    add_into(stream, render_long(std::vector<float>(n, 0.0f), rate, settings.mics, rf));
    SoundWatcher watcher(settings.watcher, settings.mics);
    const auto replay = replay_through_watcher(watcher, stream, static_cast<std::size_t>(rate / 100));
    for (const auto& ev : replay.events) false_alarms += std::holds_alternative<LoudSound>(ev.event) ? 1 : 0;
    background_s += per_bg_s;
  }

  std::vector<double> abs_err;
  for (double e : errors_ms) abs_err.push_back(std::abs(e));
  std::cout << "clips " << clips.size() << ", detected " << detected << ", within ±" << o.tolerance_ms << " ms " << hits
            << ", |error| median " << median(abs_err) << " ms, background " << background_s / 60 << " min, false alarms "
            << false_alarms << "\n";
  nlohmann::json result = {{"hit_rate", static_cast<double>(hits) / static_cast<double>(clips.size())},
                           {"onset_error_ms_median", median(errors_ms)},
                           {"false_alarms_per_10min", false_alarms / (background_s / 600.0)}};
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "onset", "Onset detection on real clips in background; false alarms on looped background", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--data", o->data, "sounds folder (or data root containing sounds/)")->required();
  app.add_option("--seed", o->seed, "random seed")->capture_default_str();
  app.add_option("--background-dbfs", o->background_dbfs, "RMS of the background recordings")->capture_default_str();
  app.add_option("--fan-dbfs", o->fan_dbfs, "RMS of the generated fan noise per mic")->capture_default_str();
  app.add_option("--min-rise", o->min_rise_db, "lowest clip peak above the background, dB")->capture_default_str();
  app.add_option("--max-rise", o->max_rise_db, "highest clip peak above the background, dB")->capture_default_str();
  app.add_option("--minutes", o->minutes, "looped background for the false-alarm count")->capture_default_str();
  app.add_option("--tolerance-ms", o->tolerance_ms, "a hit is an onset within this of the truth")->capture_default_str();
  app.add_option("--loud-db", o->loud_db, "truth: level over the background that counts as loud")->capture_default_str();
  app.add_option("--rt60", o->rt60, "room reverberation, s")->check(CLI::Range(0.0, 2.0));
  app.add_option("--config", o->config, "config file")->check(CLI::ExistingFile);
  app.add_option("--set", o->overrides, "override a config value: KEY.PATH=VALUE (repeatable)");
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
