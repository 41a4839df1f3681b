#include "server/motion/retrain_jobs.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

#include "core/util/utc_time.hpp"
#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/motion_eval.hpp"
#include "models/motion/motion_generator.hpp"
#include "models/motion/motion_trainer.hpp"
#include "server/http/router.hpp"

namespace startle::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string utc_iso() { return utc_now(kUtcIso); }

std::string job_id() {
  static std::atomic<int> counter{0};
  return std::string("retrain-") + utc_now(kUtcCompact) + "-" + std::to_string(++counter);
}

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled: the server is shutting down") {}
};

std::vector<motion::MotionClip> synthetic_clips(const std::string& fear_class, int count) {
  const auto& known = motion::synthesiser_classes();
  if (count <= 0 || std::find(known.begin(), known.end(), fear_class) == known.end()) return {};
  motion::SynthOptions so;  // seed 1, as `startle synth motion` (the shipped networks' data)
  so.demos_per_class = count;
  return motion::synthesise_dataset({fear_class}, so);
}

json params_json(const RetrainParams& p) {
  return {{"fear_class", p.fear_class}, {"synthetic_demos", p.synthetic_demos}, {"epochs", p.epochs},
          {"patience", p.patience}, {"max_seconds", p.max_seconds}, {"hidden", p.hidden}, {"mixtures", p.mixtures},
          {"seed", p.seed}, {"eval_samples", p.eval_samples}, {"max_realism_ratio", p.max_realism_ratio},
          {"min_diversity_ratio", p.min_diversity_ratio}};
}

}  // namespace

RetrainEnv retrain_env(const config::Config& cfg) {
  RetrainEnv env;
  const json& m = cfg.root.at("motion");
  env.models_dir = m.at("models_dir").get<std::string>();
  env.classes = m.at("classes").get<std::vector<std::string>>();
  env.temperature = m.at("temperature").get<double>();
  env.sample_max_seconds = m.at("max_seconds").get<double>();
  env.work_dir = fs::path(cfg.root.at("server").at("data_dir").get<std::string>()) / "motion" / "retrain";
  const json& r = cfg.root.at("recorder").at("retrain");
  RetrainParams& d = env.defaults;
  d.synthetic_demos = r.at("synthetic_demos").get<int>();
  d.epochs = r.at("epochs").get<int>();
  d.patience = r.at("patience").get<int>();
  d.max_seconds = r.at("max_seconds").get<double>();
  d.hidden = r.at("hidden").get<int>();
  d.mixtures = r.at("mixtures").get<int>();
  d.seed = r.at("seed").get<std::uint64_t>();
  d.eval_samples = r.at("eval_samples").get<int>();
  d.max_realism_ratio = r.at("max_realism_ratio").get<double>();
  d.min_diversity_ratio = r.at("min_diversity_ratio").get<double>();
  return env;
}

RetrainJobs::RetrainJobs(RetrainEnv env, const DemonstrationStore& demos) : env_(std::move(env)), demos_(demos) {}

RetrainJobs::~RetrainJobs() {
  cancel_ = true;
  if (worker_.joinable()) worker_.join();
}

json RetrainJobs::start(const RetrainParams& params) {
  if (std::find(env_.classes.begin(), env_.classes.end(), params.fear_class) == env_.classes.end())
    throw HttpError(http::status::unprocessable_entity, "unknown fear class '" + params.fear_class + "'",
                    {{"classes", env_.classes}});
  const std::size_t recorded = demos_.of_class(params.fear_class).size();
  const auto& known = motion::synthesiser_classes();
  const bool synthesisable = std::find(known.begin(), known.end(), params.fear_class) != known.end();
  const std::size_t synthetic = synthesisable ? static_cast<std::size_t>(params.synthetic_demos) : 0;
  if (recorded + synthetic < 3)
    throw HttpError(http::status::unprocessable_entity, "training needs at least 3 demonstrations of the class",
                    {{"recorded", recorded}, {"synthetic", synthetic}});
  std::lock_guard lock(mutex_);
  if (!running_.empty())
    throw HttpError(http::status::conflict, "a retraining job is already running", {{"id", running_}});
  if (worker_.joinable()) worker_.join();  // the previous job has finished
  const std::string id = job_id();
  json job = {{"id", id}, {"fear_class", params.fear_class}, {"status", "queued"}, {"done", false},
              {"progress", 0.0}, {"epoch", 0}, {"epochs", json::array()}, {"params", params_json(params)},
              {"data", {{"recorded", recorded}, {"synthetic", synthetic}}}, {"created", utc_iso()}};
  jobs_[id] = job;
  running_ = id;
  worker_ = std::thread([this, id, params] { run(id, params); });
  return job;
}

std::optional<json> RetrainJobs::status(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second;
}

json RetrainJobs::list() const {
  std::lock_guard lock(mutex_);
  json out = json::array();
  for (const auto& [id, job] : jobs_) {
    json j = job;
    j.erase("epochs");
    out.push_back(std::move(j));
  }
  return out;
}

void RetrainJobs::update(const std::string& id, const json& patch) {
  std::lock_guard lock(mutex_);
  jobs_[id].merge_patch(patch);
}

void RetrainJobs::run(const std::string& id, RetrainParams p) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    update(id, {{"status", "training"}, {"started", utc_iso()}});
    motion::TrainOptions to;
    to.seed = p.seed;
    to.max_epochs = p.epochs;
    to.patience = p.patience;
    to.max_seconds = p.max_seconds;
    to.shape.hidden = p.hidden;
    to.shape.mixtures = p.mixtures;
    std::vector<motion::MotionClip> clips = synthetic_clips(p.fear_class, p.synthetic_demos);
    // The trainer needs a window + 1 frames at its rate; shorter recordings (possible when
    // recorder.min_duration_s is lowered) are left out and listed instead of failing the job.
    std::vector<motion::MotionClip> recorded;
    json recorded_ids = json::array(), skipped = json::array();
    for (auto& c : demos_.of_class(p.fear_class)) {
      if (static_cast<int>(motion::resample_clip(c, to.fps).frames.size()) < to.shape.window + 1) {
        skipped.push_back(c.id);
        continue;
      }
      recorded_ids.push_back(c.id);
      recorded.push_back(std::move(c));
    }
    clips.insert(clips.end(), recorded.begin(), recorded.end());
    update(id, {{"data", {{"recorded", recorded.size()}, {"skipped_short", skipped}}}});
    if (clips.size() < 3) throw std::runtime_error("fewer than 3 demonstrations are long enough to train on");
    spdlog::info("retrain {}: '{}' on {} demonstrations ({} recorded)", id, p.fear_class, clips.size(), recorded.size());

    motion::TrainReport report;
    motion::MotionNetwork net =
        motion::train_motion_network(clips, p.fear_class, to, &report, [&](const motion::EpochReport& e) {
          if (cancel_) throw Cancelled();
          const double by_epochs = double(e.epoch) / p.epochs;
          const double by_time = p.max_seconds > 0 ? e.seconds / p.max_seconds : 0.0;
          std::lock_guard lock(mutex_);
          json& job = jobs_[id];
          job["epoch"] = e.epoch;
          job["progress"] = std::min(0.9, 0.9 * std::max(by_epochs, by_time));
          job["epochs"].push_back({{"epoch", e.epoch}, {"train_nll", e.train_nll}, {"validation_nll", e.validation_nll}});
        });
    const auto& classes = env_.classes;
    net.info["class_index"] = std::find(classes.begin(), classes.end(), p.fear_class) - classes.begin();
    net.info["data"] = "recorder retrain " + id + ": " + std::to_string(clips.size() - recorded.size()) +
                       " synthetic (seed 1) + " + std::to_string(recorded.size()) + " recorded";
    net.info["recorded_ids"] = recorded_ids;
    fs::create_directories(env_.work_dir);
    const fs::path candidate = env_.work_dir / (id + ".motion");
    motion::save_motion_network(net, candidate);
    update(id, {{"status", "evaluating"}, {"progress", 0.9}, {"candidate_file", candidate.string()},
                {"train", {{"best_validation_nll", report.best_validation_nll}, {"epochs", report.epochs},
                           {"best_epoch", report.best_epoch}, {"train_windows", report.train_windows},
                           {"validation_windows", report.validation_windows}, {"seconds", report.seconds}}}});
    if (cancel_) throw Cancelled();

    // Scored exactly as `startle eval motion --class <class>` scores a network.
    const motion::MotionGenerator generator(std::vector<motion::MotionNetwork>{net});
    motion::MotionEvalOptions eo;
    eo.samples = p.eval_samples;
    eo.sample.temperature = env_.temperature;
    eo.sample.max_seconds = env_.sample_max_seconds;
    const auto r = motion::evaluate_motion_class(generator, p.fear_class, clips, eo);
    const json eval = {{"nll", r.nll}, {"progress_error", r.progress_error}, {"realism_ratio", r.realism_ratio},
                       {"diversity_ratio", r.diversity_ratio}, {"identical_pairs", r.identical_pairs},
                       {"heldout", r.heldout}};
    std::vector<std::string> failed;
    if (!std::isfinite(r.nll)) failed.push_back("nll is not finite");
    if (!(r.realism_ratio <= p.max_realism_ratio)) failed.push_back("realism_ratio above max_realism_ratio");
    if (!(r.diversity_ratio >= p.min_diversity_ratio)) failed.push_back("diversity_ratio below min_diversity_ratio");
    if (r.identical_pairs != 0) failed.push_back("identical generated pairs");
    json patch = {{"eval", eval}, {"passed", failed.empty()}, {"gate_failures", failed}};

    if (failed.empty()) {
      fs::create_directories(env_.models_dir);
      const fs::path live = motion::motion_network_file(env_.models_dir, p.fear_class);
      if (fs::exists(live)) {
        // Kept beside the live file under an extension MotionGenerator::load does not pick up.
        const fs::path previous = env_.models_dir / (p.fear_class + "." + id + ".motion-prev");
        fs::copy_file(live, previous, fs::copy_options::overwrite_existing);
        patch["previous_file"] = previous.string();
      }
      const fs::path tmp = env_.models_dir / (p.fear_class + ".motion.part");
      fs::copy_file(candidate, tmp, fs::copy_options::overwrite_existing);
      fs::rename(tmp, live);  // atomic: a reader sees the old network or the new one
      patch["model_file"] = live.string();
      patch["status"] = "swapped";
      patch["note"] = "the fear module loads its networks at start: restart the server to use the new one";
    } else {
      patch["status"] = "rejected";
    }
    patch["done"] = true;
    patch["progress"] = 1.0;
    spdlog::info("retrain {}: {} (realism {:.3f}, diversity {:.3f})", id, patch["status"].get<std::string>(),
                 r.realism_ratio, r.diversity_ratio);
    update(id, patch);
  } catch (const std::exception& e) {
    spdlog::error("retrain {} failed: {}", id, e.what());
    update(id, {{"status", "failed"}, {"done", true}, {"error", e.what()}});
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard lock(mutex_);
  jobs_[id]["seconds"] = seconds;
  jobs_[id]["finished"] = utc_iso();
  running_.clear();
}

}  // namespace startle::server
