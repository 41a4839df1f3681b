// `startle train motion --data DIR --class NAME|--all --out DIR [--seed N]
// [--real DIR --labels FILE [--synthetic-weight W] [--exclude-subject S]…]`: trains one
// BiLSTM-MDN per fear class on motion clips and writes <out>/<class>.motion. With --real, each
// class learns from the recorded clips the labels file gives it (their reaction onset re-cut to a
// startle's 70–140 ms, reaction_onset.hpp), and the --data clips of that class join with weight W.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <random>

#include "core/config/config_loader.hpp"
#include "core/util/logging.hpp"
#include "models/motion/fear_labels.hpp"
#include "models/motion/motion_generator.hpp"
#include "models/motion/reaction_onset.hpp"
#include "models/motion/motion_trainer.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct TrainCommandOptions {
  std::string data, out, config, only_class, real, labels;
  std::vector<std::string> exclude_subjects;
  double synthetic_weight = 0.25, lead_min_ms = 70, lead_max_ms = 140;
  int min_real = 3;
  bool all = false, json = false;
  std::uint64_t seed = 1;
  int epochs = 60, patience = 12, batch = 64;
  double max_seconds = 0, learning_rate = 2e-3, input_noise = 0.1;
  int hidden = 64, mixtures = 15;
};

int run(const TrainCommandOptions& o) {
  using namespace startle;
  if (o.all == !o.only_class.empty()) throw cli::UsageError("give exactly one of --class NAME or --all");
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config));
  setup_logging(cfg.at("log.level").get<std::string>(), cfg.at("log.file").get<std::string>());
  const auto configured = cfg.at("motion.classes").get<std::vector<std::string>>();
  std::vector<std::string> classes = configured;
  if (!o.all) {
    if (std::find(configured.begin(), configured.end(), o.only_class) == configured.end())
      throw cli::UsageError("unknown fear class '" + o.only_class + "' (see motion.classes)");
    classes = {o.only_class};
  }
  if (o.real.empty() != o.labels.empty()) throw cli::UsageError("--real and --labels go together");
  if (o.lead_min_ms > o.lead_max_ms) throw cli::UsageError("--onset-lead-min-ms is above --onset-lead-max-ms");
  const auto clips = motion::read_motion_dir(o.data);
  // Recorded clips, labelled and onset-aligned once; the lead is drawn per clip from the seed.
  std::vector<motion::MotionClip> real;
  std::size_t excluded = 0, too_short = 0;
  if (!o.real.empty()) {
    const auto labels = motion::read_fear_labels(o.labels, configured);
    std::mt19937_64 lead_rng(o.seed);
    std::uniform_real_distribution<double> lead(o.lead_min_ms / 1000.0, o.lead_max_ms / 1000.0);
    for (auto& c : motion::apply_fear_labels(motion::read_motion_dir(o.real), labels, o.labels)) {
      const double lead_s = lead(lead_rng);
      if (std::find(o.exclude_subjects.begin(), o.exclude_subjects.end(), c.subject) != o.exclude_subjects.end()) {
        ++excluded;
        continue;
      }
      motion::MotionClip aligned = motion::align_reaction_onset(c, lead_s);
      // The network needs a full input window and a target frame at its rate.
      if (aligned.duration_s() < (motion::NetShape{}.window + 1) / motion::TrainOptions{}.fps) {
        ++too_short;
        continue;
      }
      aligned.source += " onset_lead_s=" + std::to_string(lead_s);
      real.push_back(std::move(aligned));
    }
  }
  std::filesystem::create_directories(o.out);
  motion::TrainOptions to;
  to.seed = o.seed;
  to.max_epochs = o.epochs;
  to.patience = o.patience;
  to.batch = o.batch;
  to.max_seconds = o.max_seconds;
  to.learning_rate = o.learning_rate;
  to.input_noise = o.input_noise;
  to.shape.hidden = o.hidden;
  to.shape.mixtures = o.mixtures;
  nlohmann::json result = {{"classes", nlohmann::json::object()}};
  for (const auto& name : classes) {
    std::vector<motion::MotionClip> mine;
    std::copy_if(real.begin(), real.end(), std::back_inserter(mine), [&](const auto& c) { return c.fear_class == name; });
    const std::size_t n_real = mine.size();
    // A class with enough recorded clips learns from them, the synthetic ones only fill in; with
    // fewer it stays synthetic-led (its few recorded clips still join, at full weight).
    const double synthetic_weight = n_real >= static_cast<std::size_t>(o.min_real) ? o.synthetic_weight : 1.0;
    std::copy_if(clips.begin(), clips.end(), std::back_inserter(mine), [&](const auto& c) { return c.fear_class == name; });
    if (mine.empty()) throw std::runtime_error("no clips of class '" + name + "' in " + o.data);
    to.clip_weights.assign(mine.size(), 1.0);
    std::fill(to.clip_weights.begin() + static_cast<std::ptrdiff_t>(n_real), to.clip_weights.end(), synthetic_weight);
    spdlog::info("training '{}' on {} recorded and {} synthetic demonstrations (synthetic weight {})", name, n_real,
                 mine.size() - n_real, synthetic_weight);
    motion::TrainReport report;
    motion::MotionNetwork net = motion::train_motion_network(mine, name, to, &report, [&](const motion::EpochReport& e) {
      spdlog::info("{} epoch {:3d}: train NLL {:.4f}  validation NLL {:.4f}  ({:.0f} s)", name, e.epoch, e.train_nll,
                   e.validation_nll, e.seconds);
    });
    net.info["class_index"] = std::find(configured.begin(), configured.end(), name) - configured.begin();
    net.info["data"] = std::filesystem::absolute(o.data).filename().string();
    if (!o.real.empty()) {
      net.info["real_data"] = std::filesystem::absolute(o.real).filename().string();
      net.info["real_clips"] = n_real;
      net.info["synthetic_weight"] = synthetic_weight;
      net.info["excluded_subjects"] = o.exclude_subjects;
    }
    const auto file = motion::motion_network_file(o.out, name);
    motion::save_motion_network(net, file);
    spdlog::info("wrote {} (best epoch {}, validation NLL {:.4f})", file.string(), report.best_epoch, report.best_validation_nll);
    result["classes"][name] = {{"best_validation_nll", report.best_validation_nll}, {"epochs", report.epochs},
                               {"best_epoch", report.best_epoch}, {"train_windows", report.train_windows},
                               {"validation_windows", report.validation_windows}, {"seconds", report.seconds},
                               {"real_clips", n_real}, {"synthetic_clips", mine.size() - n_real},
                               {"synthetic_weight", synthetic_weight}};
  }
  if (!o.real.empty()) {
    result["excluded_real_clips"] = excluded;
    result["too_short_real_clips"] = too_short;
  }
  cli::print_result(result, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"train", "motion", "Train the fear-motion BiLSTM-MDN networks",
                                                [](CLI::App& app) {
  auto o = std::make_shared<TrainCommandOptions>();
  app.add_option("--data", o->data, "folder of motion clip JSON files")->required()->check(CLI::ExistingDirectory);
  app.add_option("--class", o->only_class, "train this fear class");
  app.add_flag("--all", o->all, "train every class in motion.classes");
  app.add_option("--out", o->out, "output folder for <class>.motion")->required();
  app.add_option("--seed", o->seed, "random seed (split, initialisation, batches, dropout)");
  app.add_option("--epochs", o->epochs, "maximum epochs")->check(CLI::Range(1, 100000));
  app.add_option("--patience", o->patience, "early-stopping patience (epochs)")->check(CLI::Range(1, 1000));
  app.add_option("--batch", o->batch, "windows per batch")->check(CLI::Range(1, 4096));
  app.add_option("--lr", o->learning_rate, "Adam learning rate")->check(CLI::Range(1e-6, 1.0));
  app.add_option("--input-noise", o->input_noise, "training input-noise std (normalised units)")->check(CLI::Range(0.0, 10.0));
  app.add_option("--max-seconds", o->max_seconds, "wall-clock budget per class (0 = none)")->check(CLI::Range(0.0, 1e6));
  app.add_option("--hidden", o->hidden, "LSTM units per direction (paper: 64)")->check(CLI::Range(1, 1024));
  app.add_option("--mixtures", o->mixtures, "Gaussians (paper: 15)")->check(CLI::Range(1, 64));
  app.add_option("--real", o->real, "folder of recorded motion clips (e.g. from import motion)")->check(CLI::ExistingDirectory);
  app.add_option("--labels", o->labels, "labels file for --real (from label motion)")->check(CLI::ExistingFile);
  app.add_option("--synthetic-weight", o->synthetic_weight,
                 "weight of the --data clips in a class with enough recorded ones")
      ->check(CLI::Range(0.01, 1.0));
  app.add_option("--min-real", o->min_real, "recorded clips a class needs to be led by them")->check(CLI::Range(3, 100000));
  app.add_option("--onset-lead-min-ms", o->lead_min_ms, "earliest reaction onset after a recorded clip's start")
      ->check(CLI::Range(0.0, 2000.0));
  app.add_option("--onset-lead-max-ms", o->lead_max_ms, "latest reaction onset after a recorded clip's start")
      ->check(CLI::Range(0.0, 2000.0));
  app.add_option("--exclude-subject", o->exclude_subjects, "leave this recorded subject out (held-out actors)");
  app.add_option("--config", o->config, "config file")->check(CLI::ExistingFile);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
