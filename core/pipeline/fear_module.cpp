#include "core/pipeline/fear_module.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <spdlog/spdlog.h>

namespace startle::pipeline {

namespace {
// The last few finished trials, kept for wait_for() callers (run-trial, bench trial), which wait
// for the trial they just started; the store keeps every trial. Each record holds its clip and
// views (about 1 MB): keeping 64 made a long-running server's RSS grow by ~60 MB (bench soak).
constexpr std::size_t kFinishedKept = 8;

// A clip belongs to the running trial when its onset is the trial's (the hearing may round it).
constexpr double kSameOnsetS = 0.25;
}  // namespace

std::uint64_t random_seed() {
  static std::mutex m;  // std::random_device is not guaranteed to be thread-safe
  static std::random_device device;
  std::lock_guard lock(m);
  const std::uint64_t hi = device(), lo = device();
  return ((hi << 32) ^ lo) & ((std::uint64_t(1) << 53) - 1);
}

const char* state_name(TrialState s) {
  switch (s) {
    case TrialState::Idle: return "idle";
    case TrialState::Armed: return "armed";
    case TrialState::Triggered: return "triggered";
    case TrialState::Reacting: return "reacting";
    case TrialState::Capturing: return "capturing";
    case TrialState::Deciding: return "deciding";
    case TrialState::Speaking: return "speaking";
    case TrialState::Done: return "done";
    case TrialState::Aborted: return "aborted";
  }
  return "?";
}

FearClassPolicy::Mode fear_class_mode_from_string(const std::string& s) {
  if (s == "random") return FearClassPolicy::Mode::Random;
  if (s == "fixed") return FearClassPolicy::Mode::Fixed;
  if (s == "per_sound") return FearClassPolicy::Mode::PerSound;
  throw std::invalid_argument("fear class mode must be random, fixed or per_sound, got \"" + s + "\"");
}

FearModule::FearModule(std::shared_ptr<robot::Robot> robot, Collaborators collaborators, FearModuleParams params,
                       EventBus& bus, SoundEmitter emitter)
    : robot_(std::move(robot)), c_(std::move(collaborators)), params_(std::move(params)), bus_(bus),
      publisher_(bus, params_.distance_scale_deg, params_.others_share), emitter_(std::move(emitter)),
      admission_(AdmissionParams{params_.scenario_onset_timeout_s, params_.sound_during_trial == "queue"},
                 [this] { return robot_->now_s(); }, [this] { return next_id(); }, [] { return random_seed(); }),
      policy_(params_.fear_class) {
  if (!robot_) throw std::invalid_argument("FearModule needs a robot");
  if (!c_.hearing || !c_.classifier || !c_.detector || !c_.motion || !c_.retarget || !c_.turn_planner || !c_.scorer)
    throw std::invalid_argument("FearModule needs every collaborator (hearing, classifier, detector, motion, retarget, turn planner, scorer)");
  if (params_.sound_during_trial != "log" && params_.sound_during_trial != "queue")
    throw std::invalid_argument("sound_during_trial must be \"log\" or \"queue\"");
  if (policy_.mode == FearClassPolicy::Mode::Fixed && policy_.fixed.empty())
    throw std::invalid_argument("fixed fear class mode needs a class");
  run_tag_ = std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                std::chrono::system_clock::now().time_since_epoch()).count() % 100000000);
}

FearModule::~FearModule() { shutdown(); }

void FearModule::start() {
  if (running_.exchange(true)) return;
  worker_ = std::thread([this] { worker_loop(); });
  robot_->start_audio([this](const robot::AudioBlock& b) { on_audio(b); });
  set_state(TrialState::Idle, "");
}

void FearModule::shutdown() {
  if (!running_) return;
  {
    std::lock_guard lock(mutex_);
    if (active_) active_->abort(cancel_reason(Cancel::Shutdown));
    running_ = false;
  }
  admission_.stop_waiting();
  cv_.notify_all();
  try {
    robot_->stop_audio();
  } catch (const std::exception& e) {
    spdlog::warn("stopping robot audio: {}", e.what());
  }
  if (worker_.joinable()) worker_.join();
}

void FearModule::arm() {
  armed_ = true;
  if (state_ == TrialState::Idle || state_ == TrialState::Done || state_ == TrialState::Aborted)
    set_state(TrialState::Armed, current_trial());
}

void FearModule::disarm() {
  armed_ = false;
  if (state_ == TrialState::Armed || state_ == TrialState::Done || state_ == TrialState::Aborted)
    set_state(TrialState::Idle, current_trial());
}

std::string FearModule::next_id() { return "t" + run_tag_ + "-" + std::to_string(++counter_); }

std::string FearModule::current_trial() const {
  {
    std::lock_guard lock(mutex_);
    if (active_) return active_->rec.id;
  }
  return admission_.reserved_id();
}

void FearModule::set_state(TrialState s, const std::string& trial_id) {
  state_ = s;
  publisher_.state(trial_id, state_name(s), armed_.load(), robot_->kind());
}

std::string FearModule::start_scenario(const std::string& scenario, const SoundEmission& sound, std::uint64_t seed,
                                       const std::string& expected_verdict) {
  if (!emitter_) throw std::logic_error("this robot cannot play scenario sounds (not simulated)");
  if (!running_) throw std::logic_error("the fear module is not started");
  TrialRequest r;
  r.id = next_id();
  r.scenario = scenario;
  r.source = scenario.empty() ? "trigger" : "scenario";
  r.seed = seed;
  r.expected = expected_verdict;
  r.true_azimuth_deg = sound.azimuth_deg;
  r.expect_after_s = robot_->now_s();
  const std::string id = r.id;
  admission_.reserve(std::move(r));
  try {
    // Onsets are heard on the robot clock: the sound's own must come after it was played
    // (with a little slack for the onset's refinement), not a sound from before.
    admission_.set_expect_after(id, emitter_(sound, seed) - 0.05);
  } catch (...) {
    admission_.withdraw(id);
    throw;
  }
  return id;
}

std::string FearModule::trigger(const audio::AudioClip& clip, double azimuth_deg, std::optional<std::uint64_t> seed) {
  audio::check_clip(clip, "trigger clip");
  if (!std::isfinite(azimuth_deg)) throw std::invalid_argument("trigger azimuth must be finite");
  const std::uint64_t s = seed ? *seed : random_seed();
  if (emitter_) {
    SoundEmission e;
    e.mono = clip.mono();
    e.sample_rate = clip.sample_rate;
    e.azimuth_deg = azimuth_deg;
    return start_scenario("", e, s);
  }
  if (!running_) throw std::logic_error("the fear module is not started");
  TrialRequest r;
  r.id = next_id();
  r.source = "trigger";
  r.seed = s;
  LoudSound onset;
  onset.t0_s = robot_->now_s();
  onset.azimuth_deg = azimuth_deg;
  onset.confidence = 1.0;
  r.onset = onset;
  r.clip = clip;
  const std::string id = r.id;
  admission_.reserve(std::move(r));
  return id;
}

void FearModule::stop() {
  {
    std::lock_guard lock(mutex_);
    if (active_) active_->abort(cancel_reason(Cancel::OperatorStop));
  }
  admission_.cancel(Cancel::OperatorStop, false);
}

void FearModule::estop() {
  armed_ = false;
  {
    std::lock_guard lock(mutex_);
    if (active_) active_->abort(cancel_reason(Cancel::EmergencyStop));
  }
  admission_.cancel(Cancel::EmergencyStop, true);
  try {
    robot_->stop();
  } catch (const std::exception& e) {
    spdlog::error("e-stop: robot.stop() failed: {}", e.what());
  }
  if (state_ == TrialState::Armed || state_ == TrialState::Done || state_ == TrialState::Aborted)
    set_state(TrialState::Idle, "");
}

void FearModule::set_fear_class_policy(FearClassPolicy policy) {
  if (policy.mode == FearClassPolicy::Mode::Fixed) {
    const auto classes = c_.motion->fear_classes();
    if (std::find(classes.begin(), classes.end(), policy.fixed) == classes.end())
      throw std::invalid_argument("unknown fear class \"" + policy.fixed + "\"");
  }
  std::lock_guard lock(mutex_);
  policy_ = std::move(policy);
}

FearClassPolicy FearModule::fear_class_policy() const {
  std::lock_guard lock(mutex_);
  return policy_;
}

void FearModule::set_sensitivity(double s) {
  if (!(s >= 0 && s <= 1)) throw std::invalid_argument("sensitivity must be in [0, 1]");
  std::lock_guard lock(hearing_mutex_);
  c_.hearing->set_sensitivity(s);
}

std::optional<TrialRecord> FearModule::wait_for(const std::string& trial_id, double timeout_s) {
  std::unique_lock lock(mutex_);
  const bool ok = cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return finished_.count(trial_id) > 0; });
  if (!ok) return std::nullopt;
  return finished_.at(trial_id);
}

std::optional<TrialRecord> FearModule::last_record() const {
  std::lock_guard lock(mutex_);
  return last_;
}

void FearModule::publish_levels(const robot::AudioBlock& block) {
  if (!(params_.audio_level_hz > 0)) return;
  try {
    if (!level_meter_) level_meter_ = std::make_unique<audio::AudioLevelMeter>(block.audio.sample_rate, params_.audio_level_hz);
    for (const auto& l : level_meter_->push(block.t_s, block.audio)) publisher_.audio_level(l);
  } catch (const std::exception& e) {
    level_meter_.reset();  // a malformed block or another rate: start afresh with the next one
    spdlog::debug("audio level: {}", e.what());
  }
}

void FearModule::on_audio(const robot::AudioBlock& block) {
  publish_levels(block);
  std::vector<HearingEvent> events;
  {
    std::lock_guard lock(hearing_mutex_);
    events = c_.hearing->push(block.t_s, block.audio);
  }
  for (auto& e : events) {
    std::shared_ptr<TrialContext> active;
    {
      std::lock_guard lock(mutex_);
      active = active_;
    }
    // A direction or a clip is never an onset of its own: it goes to the trial of its onset, if any.
    const bool of_active = active && std::fabs(e.onset.t0_s - active->rec.onset.t0_s) < kSameOnsetS;
    if (e.kind == HearingEvent::Kind::Direction) {
      if (of_active) active->set_refined_direction(e.onset);
      continue;
    }
    if (e.kind == HearingEvent::Kind::Clip) {
      if (of_active) active->add_clip(std::move(e));
      continue;
    }
    const auto d = admission_.on_onset(e.onset, armed_);
    using Outcome = OnsetDecision::Outcome;
    if (d.outcome == Outcome::Heard || d.outcome == Outcome::Started) continue;
    const std::string trial = active ? active->rec.id : "";
    const double t = active ? e.onset.t0_s - active->rec.onset.t0_s : 0.0;
    publisher_.other_sound(e.onset, trial, t, d.reason, d.outcome == Outcome::Queued);
  }
}

void FearModule::remember(const TrialRecord& rec) {
  std::lock_guard lock(mutex_);
  finished_[rec.id] = rec;
  finished_order_.push_back(rec.id);
  while (finished_order_.size() > kFinishedKept) {
    finished_.erase(finished_order_.front());
    finished_order_.pop_front();
  }
  last_ = rec;
}

void FearModule::record_not_started(const Admitted& a) {
  // The trial never began: record it as aborted so callers waiting on its id hear why.
  TrialRecord rec;
  rec.id = a.request.id;
  rec.scenario = a.request.scenario;
  rec.source = a.request.source;
  rec.seed = a.request.seed;
  rec.state = "aborted";
  rec.abort_reason = a.not_started;
  rec.abort_stage = "armed";
  rec.expected_verdict = a.request.expected;
  rec.true_azimuth_deg = a.request.true_azimuth_deg;
  remember(rec);
  publisher_.not_started(rec);
  set_state(TrialState::Aborted, rec.id);
  cv_.notify_all();
}

void FearModule::worker_loop() {
  while (running_) {
    auto admitted = admission_.next(std::chrono::milliseconds(20));
    if (!running_) return;
    if (!admitted) continue;
    if (!admitted->not_started.empty()) {
      record_not_started(*admitted);
      continue;
    }
    TrialRequest& r = admitted->request;
    TrialRecord rec;
    rec.id = r.id;
    rec.scenario = r.scenario;
    rec.source = r.source;
    rec.seed = r.seed;
    rec.onset = *r.onset;
    rec.true_azimuth_deg = r.true_azimuth_deg;
    rec.expected_verdict = r.expected;
    auto trial = std::make_shared<TrialContext>(std::move(rec), params_.trial_timeout_s);
    if (r.clip) {
      trial->hears_refined_direction = false;
      HearingEvent ce;
      ce.kind = HearingEvent::Kind::Clip;
      ce.onset = *r.onset;
      ce.clip_start_s = r.onset->t0_s;
      ce.clip = std::move(*r.clip);
      trial->add_clip(std::move(ce));
    }
    {
      std::lock_guard lock(mutex_);
      active_ = trial;
    }
    run_trial(*trial);
    // Free for the next trial before anyone waiting on this one hears it ended, so a caller can
    // start the next trial as soon as wait_for() returns.
    {
      std::lock_guard lock(mutex_);
      active_.reset();
    }
    admission_.trial_ended();
    remember(trial->rec);
    cv_.notify_all();
  }
}

std::string FearModule::choose_fear_class(std::mt19937_64& rng, const std::string& sound_class) const {
  const auto policy = fear_class_policy();
  const auto classes = c_.motion->fear_classes();
  if (classes.empty()) throw std::runtime_error("the motion generator has no fear classes");
  auto random_class = [&] { return classes[std::uniform_int_distribution<std::size_t>(0, classes.size() - 1)(rng)]; };
  switch (policy.mode) {
    case FearClassPolicy::Mode::Fixed: return policy.fixed;
    case FearClassPolicy::Mode::PerSound: {
      const auto it = policy.per_sound.find(sound_class);
      if (it != policy.per_sound.end()) return it->second;
      return policy.fallback.empty() ? random_class() : policy.fallback;
    }
    case FearClassPolicy::Mode::Random: break;
  }
  return random_class();
}

void FearModule::finish(TrialContext& t) {
  auto& rec = t.rec;
  const bool aborted = !rec.abort_reason.empty();
  rec.state = aborted ? "aborted" : "done";
  const double now_rel = robot_->connected() ? robot_->now_s() - rec.onset.t0_s : -1;
  rec.timings.total_ms = now_rel * 1000.0;
  if (aborted) spdlog::warn("trial {} aborted in {}: {}", rec.id, rec.abort_stage, rec.abort_reason);
  publisher_.ended(rec, now_rel);
  set_state(aborted ? TrialState::Aborted : TrialState::Done, rec.id);
  if (armed_) set_state(TrialState::Armed, rec.id);
}

}  // namespace startle::pipeline
