// `startle eval onset`: onset detection on the real clips placed over a realistic background
// (a recorded background loop at speech level + fan noise), streamed through SoundWatcher in
// 10 ms blocks, against a truth computed from the clean clip; false alarms on the `_background`
// recordings looped for ten minutes. See core/audio/onset_evaluation.hpp for the placement and
// the truth definition.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "core/audio/audio_settings.hpp"
#include "core/audio/clip_dataset.hpp"
#include "core/audio/onset_evaluation.hpp"
#include "core/config/config_loader.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

using namespace startle::audio;

struct Options {
  std::string data;
  std::string config;
  std::string per_clip;
  std::string fold = "all";
  std::vector<std::string> overrides;
  OnsetEvalOptions eval;
  bool json = false;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

void write_per_clip(const std::string& file, const OnsetEvalResult& r, double tolerance_ms) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file);
  out << "file,label,rise_db,truth_s,truth_spread_ms,attack_ms,detected,error_ms,level_dbfs,hit,clip_db_between,background_db_between\n";
  const double nan = std::nan("");
  for (const auto& c : r.clips)
    out << c.path.filename().string() << ',' << c.label << ',' << c.rise_db << ',' << c.truth_s << ',' << c.truth_spread_ms << ',' << c.attack_ms << ','
        << c.detected << ',' << (c.detected ? c.error_ms : nan) << ',' << c.level_dbfs << ',' << c.hit(tolerance_ms) << ','
        << (c.detected ? c.clip_db_between : nan) << ',' << (c.detected ? c.background_db_between : nan) << '\n';
}

// What the misses have in common, so a change to the detector can be aimed at one cause.
void print_miss_causes(const OnsetEvalResult& r, const OnsetEvalOptions& e) {
  int missed = 0, early_same_sound = 0, early_background = 0, early_other = 0, late = 0;
  std::vector<double> late_attack;
  for (const auto& c : r.clips) {
    if (c.hit(e.tolerance_ms)) continue;
    if (!c.detected) {
      ++missed;
    } else if (c.error_ms > 0) {
      ++late;
      late_attack.push_back(c.attack_ms);
    } else if (c.clip_db_between >= e.emerge_db && c.clip_db_between >= c.background_db_between) {
      ++early_same_sound;
    } else if (c.background_db_between > c.clip_db_between) {
      ++early_background;
    } else {
      ++early_other;
    }
  }
  std::cout << "misses: " << missed << " not detected; " << early_same_sound
            << " early on a quieter start of the same clip (the clip is above the emergence level in between, the truth split it off at a dip); "
            << early_background << " early on a background burst (louder than the clip in between); " << early_other << " early otherwise; " << late
            << " late (their attack, truth to first loud frame: median " << quantile(late_attack, 0.5) << " ms)\n";
  const double spread = e.tolerance_ms / 2;
  const auto defined = std::count_if(r.clips.begin(), r.clips.end(), [&](const auto& c) { return c.truth_spread_ms <= spread; });
  const auto defined_hits = std::count_if(r.clips.begin(), r.clips.end(), [&](const auto& c) { return c.truth_spread_ms <= spread && c.hit(e.tolerance_ms); });
  std::cout << "clips whose truth moves ≤ " << spread << " ms with the emergence level ±1 dB and dip tolerance 0.5–3 ms: " << defined_hits << " of "
            << defined << " within ±" << e.tolerance_ms << " ms (the other " << r.clips.size() - static_cast<std::size_t>(defined)
            << " have no onset defined that closely)\n";
  for (double attack : {10.0, 20.0, 50.0}) {
    const auto n = std::count_if(r.clips.begin(), r.clips.end(), [&](const auto& c) { return c.attack_ms <= attack; });
    const auto hits = std::count_if(r.clips.begin(), r.clips.end(), [&](const auto& c) { return c.attack_ms <= attack && c.hit(e.tolerance_ms); });
    std::cout << "clips with attack ≤ " << attack << " ms: " << hits << " of " << n << " within ±" << e.tolerance_ms << " ms\n";
  }
}

int run(Options o) {
  using namespace startle;
  if (!(o.eval.min_rise_db > 0 && o.eval.max_rise_db >= o.eval.min_rise_db)) throw cli::UsageError("need 0 < --min-rise ≤ --max-rise");
  if (!(o.eval.minutes >= 0 && o.eval.minutes <= 600)) throw cli::UsageError("--minutes must be in [0, 600]");
  if (!(o.eval.loud_db < o.eval.min_rise_db)) throw cli::UsageError("--loud-db must be below --min-rise");
  o.eval.fold = o.fold == "all" ? -1 : o.fold == "even" ? 0 : o.fold == "odd" ? 1 : -2;
  if (o.eval.fold == -2) throw cli::UsageError("--fold must be all, even or odd");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config), o.overrides);
  const AudioSettings settings = audio_settings_from_json(cfg.root.at("audio"));
  const auto clips = list_dataset_clips(o.data, false);
  const auto backgrounds = list_dataset_clips(o.data, true);
  const OnsetEvalResult r = evaluate_onsets(clips, backgrounds, settings, o.eval);
  if (r.clips.empty()) throw audio::AudioError("no clips in this fold");
  const double tol = o.eval.tolerance_ms;

  std::cout << "placement: clip peak (5 ms frame) " << o.eval.min_rise_db << ".." << o.eval.max_rise_db << " dB above a "
            << o.eval.background_dbfs << " dBFS looped background recording + " << o.eval.fan_dbfs << " dBFS fan noise, after "
            << o.eval.lead_s << " s of background; truth from the clean clip: first 5 ms frame " << o.eval.loud_db
            << " dB above the background, back on the 1 ms envelope to " << o.eval.emerge_db << " dB above it (dips shorter than " << o.eval.truth_gap_ms << " ms do not end the sound)\n";
  std::vector<double> err, abs_err;
  int detected = 0;
  for (const auto& c : r.clips) {
    if (!c.detected) {
      spdlog::info("{} ({}): not detected (rise {:.1f} dB, attack {:.1f} ms)", c.path.filename().string(), c.label, c.rise_db, c.attack_ms);
      continue;
    }
    ++detected;
    err.push_back(c.error_ms);
    abs_err.push_back(std::abs(c.error_ms));
    if (!c.hit(tol))
      spdlog::info("{} ({}): onset error {:.1f} ms (truth {:.3f} s into the clip, rise {:.1f} dB, attack {:.1f} ms)", c.path.filename().string(),
                   c.label, c.error_ms, c.truth_s, c.rise_db, c.attack_ms);
  }
  std::cout << "fold " << o.fold << ": clips " << r.clips.size() << ", detected " << detected << ", within ±" << tol << " ms "
            << std::count_if(r.clips.begin(), r.clips.end(), [&](const auto& c) { return c.hit(tol); }) << "\n";
  std::cout << "onset error ms (detected − truth): min " << quantile(err, 0) << " p5 " << quantile(err, 0.05) << " p25 " << quantile(err, 0.25)
            << " median " << quantile(err, 0.5) << " p75 " << quantile(err, 0.75) << " p95 " << quantile(err, 0.95) << " max "
            << quantile(err, 1) << "\n";
  std::cout << "|error| ms: median " << quantile(abs_err, 0.5) << " p90 " << quantile(abs_err, 0.9) << " p99 " << quantile(abs_err, 0.99);
  for (double b : {1.0, 2.0, 5.0, 10.0, 20.0})
    std::cout << "; ≤" << b << " ms " << std::count_if(abs_err.begin(), abs_err.end(), [&](double e) { return e <= b; });
  std::cout << "\nfalse alarms " << r.false_alarms << " in " << r.background_s / 60 << " min of background\n";
  print_miss_causes(r, o.eval);
  if (!o.per_clip.empty()) write_per_clip(o.per_clip, r, tol);
  nlohmann::json result = {{"hit_rate", r.hit_rate(tol)}, {"onset_error_ms_median", quantile(err, 0.5)},
                           {"false_alarms_per_10min", r.false_alarms_per_10min()},
                           {"suppressor", settings.watcher.suppressor.enabled}};
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "onset", "Onset detection on real clips in background; false alarms on looped background", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto& e = o->eval;
  app.add_option("--data", o->data, "sounds folder (or data root containing sounds/)")->required();
  app.add_option("--seed", e.seed, "random seed")->capture_default_str();
  app.add_option("--background-dbfs", e.background_dbfs, "RMS of the background recordings")->capture_default_str();
  app.add_option("--fan-dbfs", e.fan_dbfs, "RMS of the generated fan noise per mic")->capture_default_str();
  app.add_option("--min-rise", e.min_rise_db, "lowest clip peak above the background, dB")->capture_default_str();
  app.add_option("--max-rise", e.max_rise_db, "highest clip peak above the background, dB")->capture_default_str();
  app.add_option("--minutes", e.minutes, "looped background for the false-alarm count (0: none)")->capture_default_str();
  app.add_option("--tolerance-ms", e.tolerance_ms, "a hit is an onset within this of the truth")->capture_default_str();
  app.add_option("--loud-db", e.loud_db, "truth: level over the background that counts as loud")->capture_default_str();
  app.add_option("--emerge-db", e.emerge_db, "truth: level over the background where the sound starts")->capture_default_str();
  app.add_option("--truth-gap-ms", e.truth_gap_ms, "truth: dips below the emergence level shorter than this do not end the sound")->capture_default_str();
  app.add_option("--rt60", e.rt60_s, "room reverberation, s")->check(CLI::Range(0.0, 2.0));
  app.add_option("--fold", o->fold, "clips to use: all, even or odd (by sorted index; for tuning on one half)")->capture_default_str();
  app.add_option("--per-clip", o->per_clip, "write a CSV with one row per clip");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
