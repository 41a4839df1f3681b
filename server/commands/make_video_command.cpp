// `startle make-video`: a trial's video (--trial ID), a survey video of several trials with a
// title card each (--trials A,B,C [--titles ...]), or a fresh default-scenario trial run on
// SimRobot, stored, and made into a video (--scenario NAME) — for scripts and reproducible checks.
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "core/config/config_loader.hpp"
#include "server/events/event_json.hpp"
#include "server/product/product_pipeline.hpp"
#include "core/store/store.hpp"
#include "core/store/trial_recorder.hpp"
#include "core/util/logging.hpp"
#include "core/video/trial_video.hpp"
#include "core/video/video_error.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"
#include "server/cli/scenario_trial.hpp"
#include "server/video/video_config.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct Options {
  std::string trial, trials, titles, scenario, data_dir, out, config, style = "analysis";
  std::uint64_t seed = 1;
  bool store = false;
  std::vector<std::string> overrides;
  bool json = false;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

// Runs one scenario trial with the real models, recording it into `store` (plus the captured
// clip, which the event stream does not carry); returns the trial id.
std::string run_and_store(const startle::config::Config& cfg, startle::store::Store& store, const Options& o) {
  using namespace startle;
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("--scenario needs robot.kind = sim");
  pipeline::EventBus bus;
  store::TrialRecorder recorder(store, [] { return std::string(); });
  auto sub = bus.subscribe([&](const pipeline::TrialEvent& e) { recorder.record(e, server::event_data(e)); }, 1 << 20);
  const auto rec = cli::run_scenario_trial(cfg, bus, o.scenario, o.seed);  // the recorder stores its clip.wav too
  bus.unsubscribe(sub);
  return rec.id;
}

int run(const Options& o) {
  using namespace startle;
  const int modes = !o.trial.empty() + !o.trials.empty() + !o.scenario.empty();
  if (modes != 1) throw cli::UsageError("give exactly one of --trial, --trials, --scenario");
  video::VideoStyle style{};
  try {
    style = video::parse_video_style(o.style);
  } catch (const video::VideoError& e) {
    throw cli::UsageError(std::string("--style: ") + e.what());
  }
  if (!o.titles.empty() && o.trials.empty()) throw cli::UsageError("--titles goes with --trials");
  if (o.out.empty() && !o.trials.empty()) throw cli::UsageError("--trials needs --out");
  if (o.out.empty() && !o.trial.empty() && !o.store) throw cli::UsageError("--trial needs --out or --store");
  auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : fs::path(o.config), o.overrides);
  setup_logging(o.json ? "warn" : cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  const fs::path data_dir = o.data_dir.empty() ? fs::path(cfg.at("server.data_dir").get<std::string>()) : fs::path(o.data_dir);
  auto settings = server::video_settings(cfg);
  settings.params.scenario_dirs.push_back(data_dir / "scenarios");
  settings.params.style = style;
  // An output file's extension chooses the format (F.mp4: H.264 + AAC), else video.format.
  if (!o.out.empty()) {
    const auto ext = fs::path(o.out).extension().string();
    if (ext == ".mp4" || ext == ".webm") {
      settings.params.encoder.format = ext.substr(1);
    } else {
      throw cli::UsageError("--out must end in .mp4 or .webm");
    }
  }
  store::Store store(data_dir);

  json result;
  video::VideoResult r;
  if (!o.trials.empty()) {
    const auto ids = split(o.trials, ',');
    r = video::render_survey_video(store, ids, o.titles.empty() ? std::vector<std::string>{} : split(o.titles, ','), o.out,
                                   settings.params);
    result["trials"] = ids;
  } else {
    const std::string id = o.scenario.empty() ? o.trial : run_and_store(cfg, store, o);
    result["trial_id"] = id;
    result["trial"] = id;
    if (!o.scenario.empty() || o.store) {
      r = video::make_trial_video(store, id, settings.params);
      result["media"] = r.file.string();
      if (!o.out.empty()) {
        fs::create_directories(fs::absolute(o.out).parent_path());
        fs::copy_file(r.file, o.out, fs::copy_options::overwrite_existing);
        r.file = o.out;
      }
    } else {
      r = video::render_trial_video(store, id, o.out, settings.params);
    }
  }
  result.update(r.to_json());
  result["style"] = o.style;
  result["data_dir"] = data_dir.string();
  if (!o.json)
    std::cout << "wrote " << r.file.string() << ": " << r.duration_s << " s (" << r.frames << " frames; trials "
              << r.trial_duration_s << " s) in " << r.encode_s << " s; sound: " << (r.sound_origin.empty() ? "none" : r.sound_origin)
              << ", speech: " << (r.speech_origin.empty() ? "none" : r.speech_origin) << "\n";
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"", "make-video", "Make a trial video, a survey video, or run a scenario and make its video",
                                                [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--trial", o->trial, "a stored trial's id");
  app.add_option("--trials", o->trials, "survey video: comma-separated trial ids, each after a title card");
  app.add_option("--titles", o->titles, "survey video: comma-separated title card texts (stimulus style: cards only with these)");
  app.add_option("--scenario", o->scenario, "run this scenario on SimRobot, store the trial, make its video");
  app.add_option("--seed", o->seed, "seed of the scenario trial");
  app.add_option("--data-dir", o->data_dir, "the store's data directory (default: server.data_dir)");
  app.add_option("--out", o->out, "output file: .mp4 (H.264 + AAC) or .webm (VP9 + Opus)");
  app.add_option("--style", o->style, "analysis (camera view, boxes, arm drawing, captions) or stimulus (the rendered robot, no text)")
      ->check(CLI::IsMember({"analysis", "stimulus"}));
  app.add_flag("--store", o->store, "also store it as the trial's video media (--trial)");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
