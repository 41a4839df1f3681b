#include "core/pipeline/fear_module.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "core/audio/audio_io.hpp"
#include "core/fusion/sentence.hpp"

namespace startle::pipeline {
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// The last few finished trials, kept for wait_for() callers (run-trial, bench trial), which wait
// for the trial they just started; the store keeps every trial. Each record holds its clip and
// views (about 1 MB): keeping 64 made a long-running server's RSS grow by ~60 MB (bench soak).
constexpr std::size_t kFinishedKept = 8;

void remember_finished(std::map<std::string, TrialRecord>& finished, std::deque<std::string>& order, const TrialRecord& rec) {
  finished[rec.id] = rec;
  order.push_back(rec.id);
  while (order.size() > kFinishedKept) {
    finished.erase(order.front());
    order.pop_front();
  }
}
constexpr double kDeg = 180.0 / M_PI;

double wrap_deg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Thrown inside a trial to leave it through the Aborted path.
struct TrialAbort {
  std::string reason;
};

json class_list(const std::vector<std::string>& names, const std::vector<float>& p) {
  std::vector<std::pair<std::string, double>> v;
  for (std::size_t i = 0; i < names.size() && i < p.size(); ++i) v.emplace_back(names[i], p[i]);
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  json out = json::array();
  for (const auto& [n, q] : v) out.push_back({{"name", n}, {"p", q}});
  return out;
}

// The clip as <dir>/<trial>-clip.wav (float, as captured); "" when it cannot be written: a full
// disk loses the stored clip, never the trial.
std::string write_clip_wav(const std::filesystem::path& dir, const std::string& trial_id, const audio::AudioClip& clip) {
  try {
    std::filesystem::create_directories(dir);
    const auto path = dir / (trial_id + "-clip.wav");
    audio::write_wav(path, clip, audio::SampleFormat::float32);
    return path.string();
  } catch (const std::exception& e) {
    spdlog::warn("trial {}: the captured clip was not written to {}: {}", trial_id, dir.string(), e.what());
    return "";
  }
}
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

struct FearModule::Trial {
  TrialRecord rec;
  Clock::time_point onset_wall;     // wall time matching the onset (robot clock mapped back)
  Clock::time_point deadline;
  std::atomic<bool> abort{false};
  std::string abort_reason;
  std::atomic<bool> finished{false};
  std::mutex m;
  std::condition_variable cv;
  std::optional<HearingEvent> clip_event;
  std::string stage = "triggered";
};

FearModule::FearModule(std::shared_ptr<robot::Robot> robot, Collaborators collaborators, FearModuleParams params,
                       EventBus& bus, SoundEmitter emitter)
    : robot_(std::move(robot)), c_(std::move(collaborators)), params_(std::move(params)), bus_(bus),
      emitter_(std::move(emitter)), policy_(params_.fear_class) {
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
    if (active_) {
      active_->abort_reason = "shutdown";
      active_->abort = true;
      active_->cv.notify_all();
    }
    running_ = false;
  }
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

std::string FearModule::next_id() {
  return "t" + run_tag_ + "-" + std::to_string(++counter_);
}

std::string FearModule::current_trial() const {
  std::lock_guard lock(mutex_);
  if (active_) return active_->rec.id;
  if (pending_) return pending_->id;
  return "";
}

void FearModule::set_state(TrialState s, const std::string& trial_id) {
  state_ = s;
  publish(event::kState, trial_id, 0.0, {{"state", state_name(s)}, {"armed", armed_.load()}, {"robot", robot_->kind()}});
}

void FearModule::publish(const std::string& type, const std::string& trial_id, double t, json data,
                         std::shared_ptr<const std::vector<std::uint8_t>> jpeg) {
  auto e = make_event(type, trial_id, t, std::move(data));
  e.jpeg = std::move(jpeg);
  bus_.publish(std::move(e));
}

std::string FearModule::start_scenario(const std::string& scenario, const SoundEmission& sound, std::uint64_t seed,
                                       const std::string& expected_verdict) {
  if (!emitter_) throw std::logic_error("this robot cannot play scenario sounds (not simulated)");
  if (!running_) throw std::logic_error("the fear module is not started");
  std::string id;
  {
    std::lock_guard lock(mutex_);
    if (active_ || pending_) throw std::logic_error("a trial is already running");
    id = next_id();
    Pending p;
    p.id = id;
    p.scenario = scenario;
    p.source = scenario.empty() ? "trigger" : "scenario";
    p.seed = seed;
    p.expected = expected_verdict;
    p.true_azimuth_deg = sound.azimuth_deg;
    p.expect_after_s = robot_->now_s();
    pending_ = std::move(p);
  }
  try {
    const double t_emit = emitter_(sound, seed);
    std::lock_guard lock(mutex_);
    if (pending_ && pending_->id == id) pending_->expect_after_s = t_emit - 0.05;
  } catch (...) {
    std::lock_guard lock(mutex_);
    pending_.reset();
    throw;
  }
  cv_.notify_all();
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
  std::lock_guard lock(mutex_);
  if (active_ || pending_) throw std::logic_error("a trial is already running");
  Pending p;
  p.id = next_id();
  p.source = "trigger";
  p.seed = s;
  LoudSound onset;
  onset.t0_s = robot_->now_s();
  onset.azimuth_deg = azimuth_deg;
  onset.confidence = 1.0;
  p.onset = onset;
  p.clip = clip;
  const std::string id = p.id;
  pending_ = std::move(p);
  cv_.notify_all();
  return id;
}

void FearModule::stop() {
  std::lock_guard lock(mutex_);
  if (active_) {
    active_->abort_reason = "operator stop";
    active_->abort = true;
    active_->cv.notify_all();
  }
  if (pending_) {
    pending_->expect_after_s = -2;  // cancelled: the worker aborts it
    cv_.notify_all();
  }
}

void FearModule::estop() {
  armed_ = false;
  {
    std::lock_guard lock(mutex_);
    queued_.reset();
    if (active_) {
      active_->abort_reason = "emergency stop";
      active_->abort = true;
      active_->cv.notify_all();
    }
    if (pending_) pending_->expect_after_s = -3;
  }
  cv_.notify_all();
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
    for (const auto& l : level_meter_->push(block.t_s, block.audio))
      publish(event::kAudioLevel, "", l.t_s,
              {{"t_s", l.t_s}, {"duration_s", l.duration_s}, {"rms_dbfs", l.rms_dbfs}, {"peak_dbfs", l.peak_dbfs},
               {"level_dbfs", *std::max_element(l.rms_dbfs.begin(), l.rms_dbfs.end())},
               {"peak_max_dbfs", *std::max_element(l.peak_dbfs.begin(), l.peak_dbfs.end())}});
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
    std::unique_lock lock(mutex_);
    if (e.kind == HearingEvent::Kind::Clip) {
      if (active_ && std::fabs(e.onset.t0_s - active_->rec.onset.t0_s) < 0.25) {
        std::lock_guard tl(active_->m);
        if (!active_->clip_event) active_->clip_event = std::move(e);
        active_->cv.notify_all();
      }
      continue;
    }
    const json data = {{"t0_s", e.onset.t0_s}, {"azimuth_deg", e.onset.azimuth_deg}, {"elevation_deg", e.onset.elevation_deg},
                       {"confidence", e.onset.confidence}, {"level_dbfs", e.onset.level_dbfs}};
    if (pending_ && !pending_->onset && e.onset.t0_s >= pending_->expect_after_s) {
      pending_->onset = e.onset;
      cv_.notify_all();
    } else if (!active_ && !pending_ && armed_) {
      Pending p;
      p.id = next_id();
      p.source = "room";
      p.seed = random_seed();
      p.onset = e.onset;
      pending_ = std::move(p);
      cv_.notify_all();
    } else if (active_ && params_.sound_during_trial == "queue" && armed_ && !queued_) {
      Pending p;
      p.id = next_id();
      p.source = "room";
      p.seed = random_seed();
      p.onset = e.onset;
      queued_ = std::move(p);
      auto d = data;
      d["ignored"] = false;
      d["queued"] = true;
      publish(event::kLoudSound, active_->rec.id, e.onset.t0_s - active_->rec.onset.t0_s, d);
    } else {
      auto d = data;
      d["ignored"] = true;
      d["reason"] = active_ ? "a trial is running" : (armed_ ? "a trial is starting" : "not armed");
      const std::string id = active_ ? active_->rec.id : "";
      const double t = active_ ? e.onset.t0_s - active_->rec.onset.t0_s : 0.0;
      publish(event::kLoudSound, id, t, d);
    }
  }
}

void FearModule::worker_loop() {
  while (true) {
    Pending p;
    {
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(20), [&] {
        return !running_ || (pending_ && (pending_->onset || pending_->expect_after_s < -1)) || (!pending_ && queued_);
      });
      if (!running_) return;
      if (!pending_ && queued_) {
        pending_ = std::move(queued_);
        queued_.reset();
      }
      if (!pending_) continue;
      const bool cancelled = pending_->expect_after_s < -1;
      const bool expired = !pending_->onset && !cancelled &&
                           robot_->now_s() > pending_->expect_after_s + params_.scenario_onset_timeout_s;
      if (!pending_->onset && !cancelled && !expired) continue;
      p = std::move(*pending_);
      pending_.reset();
      if (cancelled || expired) {
        // The trial never began: record it as aborted so callers waiting on its id hear why.
        TrialRecord rec;
        rec.id = p.id;
        rec.scenario = p.scenario;
        rec.source = p.source;
        rec.seed = p.seed;
        rec.state = "aborted";
        rec.abort_reason = expired ? "sound not detected" : (p.expect_after_s < -2.5 ? "emergency stop" : "operator stop");
        rec.abort_stage = "armed";
        rec.expected_verdict = p.expected;
        rec.true_azimuth_deg = p.true_azimuth_deg;
        remember_finished(finished_, finished_order_, rec);
        last_ = rec;
        lock.unlock();
        publish(event::kTrialAborted, rec.id, 0.0, {{"reason", rec.abort_reason}, {"stage", rec.abort_stage}});
        set_state(TrialState::Aborted, rec.id);
        cv_.notify_all();
        continue;
      }
    }
    auto trial = std::make_shared<Trial>();
    trial->rec.id = p.id;
    trial->rec.scenario = p.scenario;
    trial->rec.source = p.source;
    trial->rec.seed = p.seed;
    trial->rec.onset = *p.onset;
    trial->rec.true_azimuth_deg = p.true_azimuth_deg;
    trial->rec.expected_verdict = p.expected;
    const double lag = std::max(0.0, robot_->now_s() - p.onset->t0_s);
    trial->onset_wall = Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(lag));
    trial->deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params_.trial_timeout_s));
    if (p.clip) {
      HearingEvent ce;
      ce.kind = HearingEvent::Kind::Clip;
      ce.onset = *p.onset;
      ce.clip_start_s = p.onset->t0_s;
      ce.clip = std::move(*p.clip);
      trial->clip_event = std::move(ce);
    }
    {
      std::lock_guard lock(mutex_);
      active_ = trial;
    }
    run_trial(*trial);
    {
      std::lock_guard lock(mutex_);
      remember_finished(finished_, finished_order_, trial->rec);
      last_ = trial->rec;
      active_.reset();
    }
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

void FearModule::run_trial(Trial& t) {
  TrialRecord& rec = t.rec;
  const double t0 = rec.onset.t0_s;
  auto rel = [&] { return robot_->now_s() - t0; };
  auto check = [&] {
    if (t.abort) throw TrialAbort{t.abort_reason.empty() ? "aborted" : t.abort_reason};
    if (Clock::now() > t.deadline) throw TrialAbort{"timeout"};
    if (!robot_->connected()) throw TrialAbort{"robot lost: disconnected"};
  };
  // Robot waits in short slices so stop/e-stop/loss are noticed within ~50 ms.
  auto wait_robot = [&](robot::MotionPart part, double timeout_s) {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    while (!robot_->wait(part, 0.05)) {
      check();
      if (Clock::now() > until) throw TrialAbort{"timeout waiting for the robot to move"};
    }
  };
  std::mt19937_64 rng(rec.seed * 0x9E3779B97F4A7C15ULL + 7);
  std::thread motion_thread, class_thread, joints_thread;
  std::exception_ptr motion_error, class_error;
  std::vector<std::future<std::vector<DetectedObject>>> detections;
  std::shared_future<void> previous_detection;  // the last view's detection job (they run in turn)
  std::vector<double> detect_ms(3, -1);
  std::atomic<double> class_ms{-1};
  std::promise<std::string> sound_class_promise;  // for per-sound fear classes
  auto sound_class_future = sound_class_promise.get_future().share();
  // Set by the classifier thread and by the abort path, possibly at once: exchange() lets exactly
  // one of them set the promise (a second set_value would throw future_error and terminate).
  std::atomic<bool> sound_class_set{false};
  auto set_sound_class = [&](const std::string& s) {
    if (!sound_class_set.exchange(true)) sound_class_promise.set_value(s);
  };
  const double plan_start_rel = rel();

  try {
    set_state(TrialState::Triggered, rec.id);
    rec.timings.onset_to_detection_ms = std::max(0.0, plan_start_rel) * 1000.0;
    const auto pose = robot_->state();
    rec.onset_head_yaw_rad = pose.angles.count("HeadYaw") ? pose.angles.at("HeadYaw") : 0.0;
    rec.onset_body_yaw_rad = pose.angles.count("BodyYaw") ? pose.angles.at("BodyYaw") : 0.0;
    rec.world_azimuth_deg = wrap_deg((rec.onset_head_yaw_rad + rec.onset_body_yaw_rad) * kDeg + rec.onset.azimuth_deg);

    // --- Reacting: the turn is the first command, before anything else is computed.
    const auto plan_wall = Clock::now();
    rec.turn_plan = c_.turn_planner->plan(rec.world_azimuth_deg);
    const double plan_ms = ms_since(plan_wall);
    robot_->turn(rec.turn_plan.target);
    rec.timings.onset_to_first_command_ms = rel() * 1000.0;
    const double turn_start_rel = rel();
    set_state(TrialState::Reacting, rec.id);
    publish(event::kTrialStarted, rec.id, rel(),
            {{"scenario", rec.scenario}, {"source", rec.source}, {"seed", rec.seed}, {"robot", robot_->kind()},
             {"expected_verdict", rec.expected_verdict}});
    json ls = {{"t0_s", t0}, {"azimuth_deg", rec.onset.azimuth_deg}, {"world_azimuth_deg", rec.world_azimuth_deg},
               {"elevation_deg", rec.onset.elevation_deg}, {"confidence", rec.onset.confidence},
               {"level_dbfs", rec.onset.level_dbfs}, {"ignored", false}};
    if (rec.true_azimuth_deg) ls["true_azimuth_deg"] = *rec.true_azimuth_deg;
    publish(event::kLoudSound, rec.id, 0.0, ls);

    if (params_.joint_event_hz > 0) {
      joints_thread = std::thread([this, &t, t0] {
        const auto period = std::chrono::duration<double>(1.0 / params_.joint_event_hz);
        while (!t.finished) {
          try {
            const auto s = robot_->state();
            publish(event::kJoints, t.rec.id, s.t_s - t0, {{"t_s", s.t_s}, {"angles", s.angles}});
          } catch (const std::exception&) {
          }
          std::unique_lock lock(t.m);
          t.cv.wait_for(lock, period, [&] { return t.finished.load(); });
        }
      });
    }

    // Arms: sample, retarget and play on their own thread (disjoint joints from the turn).
    const auto policy = fear_class_policy();
    motion_thread = std::thread([&, policy] {
      try {
        std::string sound_class;
        if (policy.mode == FearClassPolicy::Mode::PerSound) {
          while (sound_class_future.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready)
            if (t.abort || t.finished) return;
          sound_class = sound_class_future.get();
        }
        rec.fear_class = choose_fear_class(rng, sound_class);
        auto w = Clock::now();
        HumanMotion motion = c_.motion->sample(rec.fear_class, rec.seed);
        rec.timings.motion_generation_ms = ms_since(w);
        w = Clock::now();
        robot::JointTrajectory traj = c_.retarget->retarget(motion);
        rec.timings.retarget_ms = ms_since(w);
        if (t.abort) return;
        robot_->play(traj);
        rec.timings.onset_to_arm_command_ms = rel() * 1000.0;
        json data = {{"fear_class", rec.fear_class}, {"seed", rec.seed},
                     {"turn", {{"head_yaw_deg", rec.turn_plan.target.head_yaw_rad * kDeg},
                               {"head_pitch_deg", rec.turn_plan.target.head_pitch_rad * kDeg},
                               {"body_yaw_deg", rec.turn_plan.target.body_yaw_rad * kDeg}}},
                     {"human", to_json(motion)}, {"joints", to_json(traj)}};
        rec.human_motion = std::move(motion);
        rec.joint_motion = std::move(traj);
        publish(event::kMotionPlanned, rec.id, rel(), std::move(data));
      } catch (...) {
        motion_error = std::current_exception();
      }
    });

    // Hearing: wait for the captured clip, classify it.
    class_thread = std::thread([&] {
      try {
        std::optional<HearingEvent> ce;
        {
          std::unique_lock lock(t.m);
          const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params_.clip_timeout_s));
          t.cv.wait_until(lock, until, [&] { return t.clip_event.has_value() || t.abort.load(); });
          if (t.abort) return;
          if (!t.clip_event) throw std::runtime_error("no clip captured within " + std::to_string(params_.clip_timeout_s) + " s");
          ce = std::move(t.clip_event);
        }
        rec.timings.clip_wait_ms = rel() * 1000.0;
        const auto w = Clock::now();
        auto probs = c_.classifier->classify(ce->clip);
        class_ms = ms_since(w);
        rec.timings.classification_ms = class_ms;
        rec.class_names = c_.classifier->class_names();
        if (probs.size() != rec.class_names.size()) throw std::runtime_error("classifier returned the wrong number of probabilities");
        rec.class_probabilities = probs;
        rec.clip_start_s = ce->clip_start_s;
        json d = {{"classes", class_list(rec.class_names, probs)}, {"clip_start_s", ce->clip_start_s},
                  {"clip_duration_s", ce->clip.duration_s()}, {"classification_ms", class_ms.load()}};
        if (!params_.clip_dir.empty())
          if (auto path = write_clip_wav(params_.clip_dir, rec.id, ce->clip); !path.empty()) d["clip_path"] = path;
        rec.clip = std::move(ce->clip);
        publish(event::kSoundClasses, rec.id, rel(), std::move(d));
        const auto ranked = rec.ranked_classes();
        set_sound_class(ranked.empty() ? "" : ranked.front().first);
      } catch (...) {
        class_error = std::current_exception();
      }
    });

    // --- Capturing: three views; each image goes to the detector while the head moves on.
    wait_robot(robot::MotionPart::Turn, params_.turn_timeout_s);
    rec.timings.turn_ms = (rel() - turn_start_rel) * 1000.0;
    set_state(TrialState::Capturing, rec.id);
    t.stage = "capturing";
    for (int v = 0; v < 3; ++v) {
      check();
      const auto w = Clock::now();
      robot_->turn(rec.turn_plan.views[static_cast<std::size_t>(v)]);
      wait_robot(robot::MotionPart::Turn, params_.turn_timeout_s);
      robot::CameraImage img = robot_->capture();
      if (img.bgr.empty()) throw std::runtime_error("camera returned an empty image");
      rec.timings.capture_ms.push_back(ms_since(w));
      ViewRecord view;
      view.index = v;
      view.view_azimuth_deg = rec.turn_plan.view_azimuths_deg[static_cast<std::size_t>(v)];
      view.head_yaw_rad = img.head_yaw_rad;
      view.head_pitch_rad = img.head_pitch_rad;
      view.body_yaw_rad = img.body_yaw_rad;
      view.t_s = img.t_s;
      view.hfov_deg = img.hfov_deg;
      view.width = img.bgr.cols;
      view.height = img.bgr.rows;
      std::vector<std::uint8_t> bytes;
      cv::imencode(".jpg", img.bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, 85});
      view.jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
      publish(event::kFrame, rec.id, rel(),
              {{"view", v}, {"view_azimuth_deg", view.view_azimuth_deg}, {"head_yaw_deg", img.head_yaw_rad * kDeg},
               {"head_pitch_deg", img.head_pitch_rad * kDeg}, {"body_yaw_deg", img.body_yaw_rad * kDeg},
               {"width", view.width}, {"height", view.height}, {"t_s", img.t_s}},
              view.jpeg);
      rec.views.push_back(std::move(view));
      // The detector runs one image at a time (one net), so each view's job first waits for the
      // previous view's: its detection_ms is then the compute alone, not time queued behind it
      // (which only exists because the simulated captures are quicker than detection).
      auto det = c_.detector;
      std::shared_future<void> previous = previous_detection;
      std::promise<void> this_done;
      previous_detection = this_done.get_future().share();
      detections.push_back(std::async(std::launch::async, [det, bgr = img.bgr, &detect_ms, v, previous,
                                                          done = std::move(this_done)]() mutable {
        if (previous.valid()) previous.wait();
        const auto w2 = Clock::now();
        try {
          auto out = det->detect(bgr);
          detect_ms[static_cast<std::size_t>(v)] = ms_since(w2);
          done.set_value();
          return out;
        } catch (...) {
          done.set_value();
          throw;
        }
      }));
    }

    // --- Deciding: collect the detections and the classes, score Eq. 2.
    set_state(TrialState::Deciding, rec.id);
    t.stage = "deciding";
    for (std::size_t v = 0; v < detections.size(); ++v) {
      while (detections[v].wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) check();
      auto& view = rec.views[v];
      view.detections = detections[v].get();
      rec.timings.detection_ms.push_back(detect_ms[v]);
      const double fx = (view.width / 2.0) / std::tan(view.hfov_deg / 2.0 / kDeg);
      const double view_dir = (view.body_yaw_rad + view.head_yaw_rad) * kDeg;
      json boxes = json::array();
      for (std::size_t i = 0; i < view.detections.size(); ++i) {
        const auto& d = view.detections[i];
        const double cx = d.box.x + d.box.width / 2.0;
        const double bearing = wrap_deg(view_dir + std::atan((view.width / 2.0 - cx) / fx) * kDeg);
        view.bearings_deg.push_back(bearing);
        auto b = to_json(d);
        b["bearing_deg"] = bearing;
        b["distance"] = fusion::normalised_angular_distance(bearing, rec.world_azimuth_deg, params_.distance_scale_deg);
        boxes.push_back(b);
      }
      publish(event::kDetections, rec.id, rel(),
              {{"view", static_cast<int>(v)}, {"width", view.width}, {"height", view.height}, {"boxes", boxes},
               {"detection_ms", detect_ms[v]}});
    }
    class_thread.join();
    if (class_error) std::rethrow_exception(class_error);
    check();

    const auto score_wall = Clock::now();
    // One observation per physical object: the same class at nearly the same bearing in two
    // overlapping views is merged, keeping the most confident sighting.
    std::vector<fusion::ObjectObservation> all;
    for (const auto& view : rec.views)
      for (std::size_t i = 0; i < view.detections.size(); ++i) {
        const auto& d = view.detections[i];
        if (d.object.empty()) continue;
        fusion::ObjectObservation o;
        o.object = d.object;
        o.confidence = d.confidence;
        o.bearing_deg = view.bearings_deg[i];
        o.distance = fusion::normalised_angular_distance(o.bearing_deg, rec.world_azimuth_deg, params_.distance_scale_deg);
        o.view = view.index;
        o.detection = static_cast<int>(i);
        all.push_back(o);
      }
    std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.confidence > b.confidence; });
    for (const auto& o : all) {
      const bool dup = std::any_of(rec.observations.begin(), rec.observations.end(), [&](const auto& k) {
        return k.object == o.object && k.view != o.view &&
               std::fabs(wrap_deg(k.bearing_deg - o.bearing_deg)) < params_.merge_bearing_deg;
      });
      if (!dup) rec.observations.push_back(o);
    }
    std::vector<fusion::SoundHypothesis> sounds;
    for (std::size_t i = 0; i < rec.class_names.size(); ++i) sounds.push_back({rec.class_names[i], rec.class_probabilities[i]});
    auto result = c_.scorer->score(sounds, rec.observations);
    rec.pairs = result.pairs;
    rec.verdict = result.verdict;
    rec.sentence = fusion::verdict_sentence(result.verdict);
    rec.timings.scoring_ms = ms_since(score_wall);
    rec.timings.onset_to_verdict_ms = rel() * 1000.0;
    double detect_total = 0;
    for (double d : rec.timings.detection_ms) detect_total += std::max(0.0, d);
    rec.timings.verdict_compute_ms = rec.timings.onset_to_detection_ms + plan_ms + detect_total +
                                     std::max(0.0, rec.timings.classification_ms) + rec.timings.scoring_ms;
    json pairs = json::array();
    for (const auto& p : rec.pairs) pairs.push_back(fusion::to_json(p));
    publish(event::kScores, rec.id, rel(), {{"pairs", pairs}, {"pie", fusion::pie_slices(rec.pairs, params_.others_share)}});
    auto vj = fusion::to_json(result.verdict);
    vj["sentence"] = rec.sentence;
    if (!rec.expected_verdict.empty()) vj["expected_verdict"] = rec.expected_verdict;
    publish(event::kVerdict, rec.id, rel(), vj);

    // --- Speaking.
    check();
    set_state(TrialState::Speaking, rec.id);
    t.stage = "speaking";
    const auto speak_wall = Clock::now();
    rec.speech = robot_->say(rec.sentence);
    rec.timings.speech_ms = ms_since(speak_wall);
    publish(event::kSpeech, rec.id, rel(),
            {{"text", rec.speech->text}, {"wav", rec.speech->wav.string()}, {"duration_s", rec.speech->duration_s}});

    motion_thread.join();
    if (motion_error) std::rethrow_exception(motion_error);
    if (params_.wait_arms_before_done) {
      // The generated motion can outlast any fixed timeout (a slow-down stretches it to 20 s and
      // more), so the allowance is counted from when the planned motion should have ended.
      double remaining_s = 0;
      if (rec.joint_motion)
        remaining_s = std::max(0.0, rec.timings.onset_to_arm_command_ms / 1000.0 + rec.joint_motion->duration_s() - rel());
      wait_robot(robot::MotionPart::Arms, remaining_s + params_.arms_timeout_s);
    }
    finish(t, false);
  } catch (const TrialAbort& a) {
    rec.abort_reason = a.reason;
  } catch (const robot::RobotError& e) {
    rec.abort_reason = std::string("robot lost: ") + e.what();
  } catch (const std::exception& e) {
    rec.abort_reason = std::string("error: ") + e.what();
  }
  if (!rec.abort_reason.empty()) {
    t.abort = true;
    t.cv.notify_all();
    set_sound_class("");
    rec.abort_stage = state_name(state_.load());
    if (rec.abort_reason == "operator stop" || rec.abort_reason == "emergency stop" || rec.abort_reason == "timeout") {
      try {
        robot_->stop();
      } catch (const std::exception& e) {
        spdlog::warn("robot.stop() after abort: {}", e.what());
      }
    }
  }
  if (motion_thread.joinable()) motion_thread.join();
  if (class_thread.joinable()) class_thread.join();
  for (auto& d : detections)
    if (d.valid()) d.wait();
  if (!rec.abort_reason.empty()) finish(t, true);
  t.finished = true;
  t.cv.notify_all();
  if (joints_thread.joinable()) joints_thread.join();
}

void FearModule::finish(Trial& t, bool aborted) {
  auto& rec = t.rec;
  rec.state = aborted ? "aborted" : "done";
  const double now_rel = robot_->connected() ? robot_->now_s() - rec.onset.t0_s : -1;
  rec.timings.total_ms = now_rel * 1000.0;
  publish(event::kTimings, rec.id, now_rel, rec.timings.to_json());
  if (aborted) {
    spdlog::warn("trial {} aborted in {}: {}", rec.id, rec.abort_stage, rec.abort_reason);
    publish(event::kTrialAborted, rec.id, now_rel, {{"reason", rec.abort_reason}, {"stage", rec.abort_stage}});
    set_state(TrialState::Aborted, rec.id);
  } else {
    json d = {{"verdict", rec.verdict ? rec.verdict->label() : ""}, {"sentence", rec.sentence},
              {"timings_ms", rec.timings.to_json()}};
    if (!rec.expected_verdict.empty()) d["expected_verdict"] = rec.expected_verdict;
    publish(event::kTrialDone, rec.id, now_rel, d);
    set_state(TrialState::Done, rec.id);
  }
  if (armed_) set_state(TrialState::Armed, rec.id);
}

}  // namespace startle::pipeline
