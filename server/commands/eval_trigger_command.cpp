// `startle eval trigger --data DIR [--n N] [--min-s 0.2] [--max-s 0.5] [--json]`: how well the
// robot localises short sounds that come the way an operator's trigger does (POST /api/trigger):
// a clip decoded like an upload, played by the simulated robot into its room from a random
// direction (the head left where the previous trial turned it), heard by the configured watcher.
// Each trial is stopped as soon as its onset is localised; the error is between the trial-frame
// azimuth the robot turned to and the direction the sound came from.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <cmath>
#include <iostream>
#include <memory>
#include <random>
#include <spdlog/spdlog.h>
#include <thread>

#include "core/audio/audio_io.hpp"
#include "core/audio/clip_dataset.hpp"
#include "core/audio/mic_array.hpp"
#include "server/product/product_pipeline.hpp"
#include "core/util/logging.hpp"
#include "core/util/percentile.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct Options {
  std::string data, config;
  std::vector<std::string> overrides;
  int n = 30;
  double min_s = 0.2, max_s = 0.5;
  std::uint64_t seed = 1;
  bool json = false;
};

int run(const Options& o) {
  using namespace startle;
  if (!(o.min_s > 0 && o.min_s <= o.max_s)) throw cli::UsageError("need 0 < --min-s ≤ --max-s");
  auto overrides = o.overrides;
  overrides.push_back("pipeline.clip_dir=");  // nothing of an eval is written to the data dir
  const auto cfg = cli::load_command_config(o.config, overrides);
  setup_logging(o.json ? "warn" : cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("eval trigger needs robot.kind = sim");
  const double refractory_s = cfg.at("audio.onset.refractory_s").get<double>();
  const auto clips = audio::list_dataset_clips(o.data, false);
  if (clips.empty()) throw std::runtime_error("no clips in " + o.data);

  pipeline::EventBus bus;
  auto product = pipeline::build_fear_module(cfg, bus);
  auto& fear = product->fear();
  std::mutex heard_mutex;
  std::condition_variable heard_cv;
  std::set<std::string> heard_trials;
  auto subscription = bus.subscribe([&](const pipeline::TrialEvent& e) {
    const auto* sound = e.as<pipeline::payload::SoundOnset>();
    if (!sound || e.trial_id.empty() || sound->ignored || sound->queued) return;
    {
      std::lock_guard lock(heard_mutex);
      heard_trials.insert(e.trial_id);
    }
    heard_cv.notify_all();
  });
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> az_dist(-180.0, 180.0), len_dist(o.min_s, o.max_s);
  std::vector<double> errors, lengths;
  int heard = 0, confusions = 0, short_files = 0;
  for (int i = 0; i < o.n; ++i) {
    const auto& c = clips[static_cast<std::size_t>(rng() % clips.size())];
    // The sound as a user would cut it: from just before its main onset, 0.2–0.5 s long.
    const audio::AudioClip file = audio::read_audio(c.path);
    const auto mono = file.mono();
    const std::size_t onset = audio::main_onset_sample(mono, file.sample_rate);
    const auto lead = static_cast<std::size_t>(0.02 * file.sample_rate);
    const std::size_t from = onset > lead ? onset - lead : 0;
    const double length_s = len_dist(rng);
    const std::size_t to = std::min(mono.size(), from + static_cast<std::size_t>(length_s * file.sample_rate));
    if (static_cast<double>(to - from) < o.min_s * file.sample_rate) {  // its sound ends too close to the file's end
      --i;
      if (++short_files > 10 * o.n) throw std::runtime_error("too few clips in " + o.data + " are long enough after their onset");
      continue;
    }
    audio::AudioClip cut;
    cut.sample_rate = file.sample_rate;
    cut.channels = {std::vector<float>(mono.begin() + static_cast<long>(from), mono.begin() + static_cast<long>(to))};
    const double azimuth = az_dist(rng);
    const std::string id = product->trigger(cut, azimuth, 0.0, nullptr, rng());
    // Stop the trial once its onset has been localised (its loud_sound event), or after 6 s.
    {
      std::unique_lock lock(heard_mutex);
      heard_cv.wait_for(lock, std::chrono::seconds(6), [&] { return heard_trials.count(id) > 0; });
    }
    fear.stop();
    const auto rec = fear.wait_for(id, 30);
    if (!rec) throw std::runtime_error("trial " + id + " did not end");
    // The watcher ignores new onsets for audio.onset.refractory_s after one: the next trigger
    // waits that long, as an operator's would.
    std::this_thread::sleep_for(std::chrono::duration<double>(refractory_s + 0.2));
    lengths.push_back(static_cast<double>(cut.frames()) / cut.sample_rate);
    if (rec->abort_stage == "armed") {
      spdlog::info("{} ({:.2f} s) from {:.1f}°: not heard", c.path.filename().string(), lengths.back(), azimuth);
      continue;
    }
    ++heard;
    const double err = audio::azimuth_error_deg(rec->world_azimuth_deg, azimuth);
    const double mirror = audio::wrap_azimuth_deg(180.0 - azimuth);
    if (audio::azimuth_error_deg(mirror, azimuth) >= 20 && audio::azimuth_error_deg(rec->world_azimuth_deg, mirror) < err)
      ++confusions;
    errors.push_back(err);
    spdlog::info("{} ({:.2f} s) from {:.1f}°: heard at {:.1f}° (head at {:.1f}°), error {:.1f}°", c.path.filename().string(),
                 lengths.back(), azimuth, rec->world_azimuth_deg,
                 (rec->onset_head_yaw_rad + rec->onset_body_yaw_rad) * 180 / M_PI, err);
  }
  fear.shutdown();
  bus.flush();
  bus.unsubscribe(subscription);
  cli::print_result({{"median_error_deg", startle::interpolated_percentile(errors, 0.5)},
                     {"p90_error_deg", startle::interpolated_percentile(errors, 0.9)},
                     {"front_back_confusion", heard ? static_cast<double>(confusions) / heard : 0.0},
                     {"heard", heard},
                     {"n", o.n},
                     {"clip_seconds", {{"min", *std::min_element(lengths.begin(), lengths.end())},
                                       {"max", *std::max_element(lengths.begin(), lengths.end())}}}},
                    o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"eval", "trigger", "Localisation of short triggered sounds through the trigger path",
                                                [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--data", o->data, "sounds folder (or data root containing sounds/)")->required();
  app.add_option("--n", o->n, "number of triggers")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--min-s", o->min_s, "shortest clip, s")->check(CLI::Range(0.05, 10.0))->capture_default_str();
  app.add_option("--max-s", o->max_s, "longest clip, s")->check(CLI::Range(0.05, 10.0))->capture_default_str();
  app.add_option("--seed", o->seed, "random seed (clips, lengths, directions)")->capture_default_str();
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
