// Retraining one fear class's motion network in the background: the synthetic demonstrations
// of the class plus the recorded ones are trained with the trainer `startle train motion` uses,
// the result is scored with the code of `startle eval motion`, and only a network that passes
// the gate replaces <models_dir>/<class>.motion (the old file is kept next to it).
#pragma once
#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/config/config_loader.hpp"
#include "server/motion/demonstration_store.hpp"

namespace startle::server {

struct RetrainParams {
  std::string fear_class;
  int synthetic_demos = 40, epochs = 60, patience = 12, hidden = 64, mixtures = 15, eval_samples = 20;
  double max_seconds = 300;
  std::uint64_t seed = 1;
  double max_realism_ratio = 1.5, min_diversity_ratio = 0.5;
};

struct RetrainEnv {
  std::filesystem::path models_dir;  // motion.models_dir: where the live networks are
  std::filesystem::path work_dir;    // candidates and job records
  std::vector<std::string> classes;  // motion.classes (a network's class_index)
  double temperature = 1.0, sample_max_seconds = 10;  // motion.temperature / max_seconds, as eval motion
  RetrainParams defaults;            // recorder.retrain
};
RetrainEnv retrain_env(const config::Config& cfg);

class RetrainJobs {
 public:
  RetrainJobs(RetrainEnv env, const DemonstrationStore& demos);
  ~RetrainJobs();  // cancels a running job (at its next epoch) and waits for it
  RetrainJobs(const RetrainJobs&) = delete;
  RetrainJobs& operator=(const RetrainJobs&) = delete;

  const RetrainEnv& env() const { return env_; }
  // Queues a job; throws HttpError 409 while another job runs, 422 with too few demonstrations.
  nlohmann::json start(const RetrainParams& params);
  std::optional<nlohmann::json> status(const std::string& id) const;
  nlohmann::json list() const;

 private:
  void run(const std::string& id, RetrainParams params);
  void update(const std::string& id, const nlohmann::json& patch);

  RetrainEnv env_;
  const DemonstrationStore& demos_;
  mutable std::mutex mutex_;
  std::map<std::string, nlohmann::json> jobs_;
  std::string running_;  // id of the job in progress, empty when idle
  std::thread worker_;
  std::atomic<bool> cancel_{false};
};

}  // namespace startle::server
