// FearModule: one trial at a time, as an explicit state machine
//   Idle/Armed -> Triggered -> Reacting -> Capturing -> Deciding -> Speaking -> Done | Aborted(reason)
// It listens to the robot's microphones through Hearing, turns toward a loud sound at once,
// plays a generated fear motion on the arms concurrently, captures three views, classifies the
// clip and detects objects (while the robot still moves), scores Eq. 2 and says the verdict.
// Every stage publishes a TrialEvent (payloads: core/pipeline/EVENTS.md).
// The stages live in their own files and return typed results: admission (which sound starts a
// trial), react (turn + arm motion), hear (clip + classification), look (views + detections),
// decide (view merge + Eq. 2); FearModule sequences them and speaks the verdict.
#pragma once
#include <filesystem>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "core/audio/audio_level.hpp"
#include "core/fusion/source_scorer.hpp"
#include "core/pipeline/admission.hpp"
#include "core/pipeline/early_decision.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_context.hpp"
#include "core/pipeline/trial_publisher.hpp"
#include "core/pipeline/trial_record.hpp"
#include "core/robot/robot.hpp"

namespace startle::pipeline {

enum class TrialState { Idle, Armed, Triggered, Reacting, Capturing, Deciding, Speaking, Done, Aborted };
const char* state_name(TrialState s);

struct FearClassPolicy {
  enum class Mode { Random, Fixed, PerSound } mode = Mode::Random;
  std::string fixed;                               // Mode::Fixed
  std::map<std::string, std::string> per_sound;    // Mode::PerSound: sound class -> fear class
  std::string fallback;                            // PerSound: for unlisted sounds ("" = random)
};
FearClassPolicy::Mode fear_class_mode_from_string(const std::string& s);  // random|fixed|per_sound

struct FearModuleParams {
  FearClassPolicy fear_class;
  // A loud sound during a trial: "log" (default: published as loud_sound with ignored=true) or
  // "queue" (one waiting onset starts a trial when the current one ends).
  std::string sound_during_trial = "log";
  double trial_timeout_s = 40;
  // The captured clip is written here as <trial>-clip.wav and named in sound_classes.clip_path,
  // so the store keeps it as the trial's "clip" media; empty: not written.
  std::filesystem::path clip_dir;
  double turn_timeout_s = 5;
  // The turn starts on the LoudSound's direction (its first 15 ms); the capture then waits until
  // this long after the onset for the hearing's refined direction (HearingEvent::Kind::Direction)
  // and re-aims the turn when that differs by more than reaim_min_deg. reaim_wait_s 0: never.
  double reaim_wait_s = 0;
  double reaim_min_deg = 10;
  double arms_timeout_s = 20;  // allowance after the planned arm motion should have ended
  double clip_timeout_s = 8;
  // When an early clip (audio.early_clips_s) names the sound; otherwise the trial waits for the
  // next clip, and the full one decides.
  EarlyDecisionRule early;
  double scenario_onset_timeout_s = 3;   // a scenario's sound must be heard within this
  double distance_scale_deg = 45.45;     // Eq. 2 distance 1 at this offset from the sound
  double merge_bearing_deg = 8;          // same object seen in two views within this = one object
  double others_share = 0.05;            // pie chart grouping
  bool wait_arms_before_done = true;
  double joint_event_hz = 10;            // "joints" events during a trial (0: none)
  double audio_level_hz = 10;            // "audio_level" events (per-channel RMS/peak dBFS) from the microphones (0: none)
};

// A trial seed nobody gave: drawn from std::random_device, so stimuli never repeat across runs or
// restarts. Below 2^53, so JSON readers (and browsers) keep it exact and it can be given back to
// replay the trial.
std::uint64_t random_seed();

struct Collaborators {
  std::unique_ptr<Hearing> hearing;
  std::shared_ptr<const SoundClassifierPort> classifier;
  std::shared_ptr<const ObjectDetectorPort> detector;
  std::shared_ptr<const MotionPort> motion;
  std::shared_ptr<const RetargetPort> retarget;
  std::shared_ptr<const TurnPlannerPort> turn_planner;
  std::shared_ptr<const fusion::SourceScorer> scorer;
};

// What start_scenario() needs: the sound and its placement; the scene is set on the robot by
// the caller (SimRobot::set_scene) or by the product's scenario runner.
struct SoundEmission {
  std::vector<float> mono;
  int sample_rate = 16000;
  double azimuth_deg = 0, elevation_deg = 0, distance_m = 2, rt60_s = 0;
  double snr_db = std::numeric_limits<double>::infinity();
};

// SimRobot-like robots can play a sound into their room; FearModule uses this for scenarios and
// triggers. Returns the robot time of the sound's first sample.
using SoundEmitter = std::function<double(const SoundEmission&, std::uint64_t seed)>;

class FearModule {
 public:
  FearModule(std::shared_ptr<robot::Robot> robot, Collaborators collaborators, FearModuleParams params, EventBus& bus,
             SoundEmitter emitter = {});
  ~FearModule();
  FearModule(const FearModule&) = delete;
  FearModule& operator=(const FearModule&) = delete;

  // Starts listening (audio from the robot). Idle until arm().
  void start();
  // Stops listening, aborts a running trial ("shutdown") and joins the worker.
  void shutdown();

  void arm();     // loud sounds from the room start trials
  void disarm();  // they are ignored (a running trial continues)
  bool armed() const { return armed_; }

  // Plays the scenario's sound into the simulated room and runs the trial it triggers (even when
  // disarmed). Returns the trial id at once; the trial aborts ("sound not detected") when no
  // onset is heard. Throws std::logic_error when a trial is running or no emitter exists.
  std::string start_scenario(const std::string& scenario, const SoundEmission& sound, std::uint64_t seed,
                             const std::string& expected_verdict = "");
  // An operator trigger with a clip and its azimuth (head frame, deg): through the simulated
  // room when an emitter exists, else straight to a trial with that onset and clip.
  std::string trigger(const audio::AudioClip& clip, double azimuth_deg, std::optional<std::uint64_t> seed = {});

  void stop();   // operator stop: aborts the running trial ("operator stop")
  void estop();  // emergency stop: robot.stop(), abort ("emergency stop"), disarm

  void set_fear_class_policy(FearClassPolicy policy);
  FearClassPolicy fear_class_policy() const;
  void set_sensitivity(double sensitivity_0_1);

  TrialState state() const { return state_; }
  std::string current_trial() const;
  // Blocks until that trial has finished (Done or Aborted); nullopt on timeout or unknown id.
  std::optional<TrialRecord> wait_for(const std::string& trial_id, double timeout_s);
  std::optional<TrialRecord> last_record() const;
  std::shared_ptr<robot::Robot> robot() const { return robot_; }
  const FearModuleParams& params() const { return params_; }

 private:
  void on_audio(const robot::AudioBlock& block);
  void publish_levels(const robot::AudioBlock& block);
  void worker_loop();
  void record_not_started(const Admitted& a);
  void run_trial(TrialContext& trial);  // fear_module_trial.cpp: the stages in order
  // After the first turn: waits (up to reaim_wait_s after the onset) for the refined direction
  // and turns again if it differs by more than reaim_min_deg.
  void reaim_turn(TrialContext& trial, const TrialGuard& guard);
  void set_state(TrialState s, const std::string& trial_id);
  std::string next_id();
  std::string choose_fear_class(std::mt19937_64& rng, const std::string& sound_class) const;
  void finish(TrialContext& trial);
  void remember(const TrialRecord& rec);

  std::shared_ptr<robot::Robot> robot_;
  Collaborators c_;
  FearModuleParams params_;
  EventBus& bus_;
  TrialPublisher publisher_;
  SoundEmitter emitter_;
  TrialAdmission admission_;

  mutable std::mutex mutex_;  // active_, finished_, last_, policy_
  std::condition_variable cv_;
  std::atomic<TrialState> state_{TrialState::Idle};
  std::atomic<bool> armed_{false};
  std::atomic<bool> running_{false};
  FearClassPolicy policy_;
  std::shared_ptr<TrialContext> active_;
  std::map<std::string, TrialRecord> finished_;
  std::deque<std::string> finished_order_;
  std::optional<TrialRecord> last_;
  std::thread worker_;
  std::mutex hearing_mutex_;
  std::unique_ptr<audio::AudioLevelMeter> level_meter_;  // audio thread only
  std::atomic<std::uint64_t> counter_{0};
  std::string run_tag_;
};

}  // namespace startle::pipeline
