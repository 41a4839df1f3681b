// The running product: the configured robot (SimRobot or NAO through the NAOqi bridge), the
// FearModule with the real models, and the scenario library — built from a validated config by
// build_fear_module, the one builder `serve`, `run-trial`, `bench trial`, `eval trigger` and
// `make-video` share. This is the composition root: it links models/ into core's ports.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "core/config/config_loader.hpp"
#include "core/pipeline/fear_module.hpp"
#include "core/pipeline/scenario.hpp"
#include "core/robot/naoqi_robot.hpp"
#include "core/robot/scene_camera.hpp"
#include "core/robot/sim_robot.hpp"

namespace startle::pipeline {

class FearPipeline {
 public:
  FearModule& fear() { return *fear_; }
  robot::Robot& robot() { return *robot_; }
  std::shared_ptr<robot::SimRobot> sim() const { return sim_; }  // null on NAO
  std::shared_ptr<robot::NaoqiRobot> naoqi() const { return naoqi_; }  // null in simulation
  const std::filesystem::path& scenario_dir() const { return scenario_dir_; }
  std::vector<Scenario> scenarios() const { return load_scenarios(scenario_dir_); }

  const std::vector<std::string>& fear_classes() const { return fear_classes_; }
  const std::vector<std::string>& sound_classes() const { return sound_classes_; }
  // The scene objects the detector can report: its class map's targets for the model's classes.
  const std::vector<std::string>& detector_objects() const { return detector_objects_; }

  // Puts the scenario's photos and room around the simulated robot and resets its pose.
  void set_scene(const Scenario& s);

  // Sets the simulated scene and room, plays the scenario's sound; returns the trial id.
  std::string start_scenario(const Scenario& s, std::uint64_t seed);

  // An operator trigger: the clip (any rate and channel count; cut to max_seconds) from that
  // direction — played into the simulated room (in `scene`'s photos and room when given), or on
  // NAO straight into a trial with that onset. Returns the trial id.
  std::string trigger(const audio::AudioClip& clip, double azimuth_deg, double elevation_deg, const Scenario* scene,
                      std::uint64_t seed, double max_seconds = 4);
  std::string start_scenario(const std::string& name, std::uint64_t seed);

 private:
  friend std::unique_ptr<FearPipeline> build_fear_module(const config::Config& cfg, EventBus& bus);
  std::shared_ptr<robot::Robot> robot_;
  std::shared_ptr<robot::SimRobot> sim_;
  std::shared_ptr<robot::NaoqiRobot> naoqi_;
  std::unique_ptr<FearModule> fear_;
  robot::SceneCameraSpec scene_base_;
  std::filesystem::path scenario_dir_;
  std::vector<std::string> fear_classes_, sound_classes_, detector_objects_;
};

// Builds robot + models + FearModule from a validated config. Every section the trial depends on
// is read here, and only here: audio (watcher, microphones, sample rate), kinematics (NAO model,
// retargeting, head turn and views), detector, sound, motion, fusion, pipeline, robot, sim and
// scenarios. The module is started (listening) but not armed.
std::unique_ptr<FearPipeline> build_fear_module(const config::Config& cfg, EventBus& bus);

// The early decision rule of the config's sound section (sound.early_min_probability,
// sound.early_agree_min_probability): the trial's and `eval sound --early-policy`'s.
EarlyDecisionRule early_decision_rule(const config::Config& cfg);

}  // namespace startle::pipeline
