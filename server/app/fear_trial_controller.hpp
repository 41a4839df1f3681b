// The TrialController `startle serve` runs: the real fear module (pipeline::FearPipeline on the
// configured robot) behind the server's control interface, with its errors mapped to statuses.
#pragma once
#include "core/audio/audio_io.hpp"
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>

#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "server/api/trial_controller.hpp"

namespace startle::pipeline {
class FearPipeline;
class LiveCamera;
}

namespace startle::server {

class FearTrialController : public TrialController {
 public:
  // Builds robot, models and fear module from the config (throws with the reason when a model
  // or the robot cannot be set up). Trial events go to `bus`.
  FearTrialController(const config::Config& cfg, pipeline::EventBus& bus);
  ~FearTrialController() override;
  FearTrialController(const FearTrialController&) = delete;
  FearTrialController& operator=(const FearTrialController&) = delete;

  nlohmann::json state() const override;
  std::vector<std::string> fear_classes() const override;
  std::vector<std::string> sound_classes() const override;
  std::vector<std::string> detector_objects() const override;

  std::string run_scenario(const std::filesystem::path& scenario_file, const RunOptions& options) override;
  std::string trigger(const TriggerRequest& request) override;

  void arm() override;
  void disarm() override;
  void stop(const std::string& reason) override;
  void estop() override;
  void set_fear_class_mode(const FearClassMode& mode) override;
  void set_sensitivity(double value) override;
  void start_live_feed(std::function<bool()> wanted) override;
  void shutdown() override;

 private:
  // Runs a control call with the fear module's exceptions turned into ControlErrors.
  template <class F>
  auto guarded(F&& f) -> decltype(f());
  void require_idle() const;
  static std::uint64_t seed_for(const RunOptions& o);  // the given seed, else a random one

  std::unique_ptr<pipeline::FearPipeline> pipeline_;
  pipeline::EventBus& bus_;
  double live_fps_;
  std::mutex live_mutex_;
  std::unique_ptr<pipeline::LiveCamera> live_;  // started by start_live_feed()
  std::mutex start_mutex_;  // one trial start at a time (check idle, then start)
  std::atomic<double> sensitivity_;
  std::atomic<bool> shut_down_{false};
  audio::UploadLimits upload_limits_;  // server.max_upload_audio_s
};

}  // namespace startle::server
