// FearModule::run_trial: the stages of one trial in order. The turn is the first command; the
// arms and the hearing run on their own threads while the head captures the views; the verdict
// waits for the detections and the sound's class; then NAO speaks and the arms finish.
#include <spdlog/spdlog.h>

#include "core/audio/audio_io.hpp"
#include "core/pipeline/decide_stage.hpp"
#include "core/pipeline/fear_module.hpp"
#include "core/pipeline/hear_stage.hpp"
#include "core/pipeline/look_stage.hpp"
#include "core/pipeline/once_value.hpp"
#include "core/pipeline/react_stage.hpp"
#include "core/pipeline/stage_thread.hpp"
#include "core/util/angles.hpp"

namespace startle::pipeline {
namespace {
constexpr double kDeg = 180.0 / M_PI;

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

// Samples the executed joints for the live view until the trial has finished.
std::thread start_joint_sampler(TrialContext& t, robot::Robot& robot, TrialPublisher& publisher, double hz) {
  if (!(hz > 0)) return {};
  return std::thread([&t, &robot, &publisher, hz] {
    const auto period = seconds(1.0 / hz);
    while (!t.finished()) {
      try {
        const auto s = robot.state();
        publisher.joints(t.rec.id, s, s.t_s - t.rec.onset.t0_s);
      } catch (const std::exception&) {
      }
      t.wait_while_running(period);
    }
  });
}
}  // namespace

void FearModule::reaim_turn(TrialContext& t, const TrialGuard& guard) {
  if (!(params_.reaim_wait_s > 0) || !t.hears_refined_direction) return;
  std::optional<LoudSound> refined;
  // In robot time: the refined direction comes with the audio, which runs on the robot's clock.
  while (!(refined = t.wait_refined_direction(Clock::now() + std::chrono::milliseconds(10))) && guard.rel() < params_.reaim_wait_s)
    guard.check();
  guard.check();
  if (!refined || !(refined->confidence > 0)) return;
  TrialRecord& rec = t.rec;
  const double world = util::wrap_degrees((rec.onset_head_yaw_rad + rec.onset_body_yaw_rad) * kDeg + refined->azimuth_deg);
  if (util::angular_difference_deg(world, rec.world_azimuth_deg) <= params_.reaim_min_deg) return;
  rec.reaimed_from_deg = rec.world_azimuth_deg;
  rec.world_azimuth_deg = world;
  rec.turn_plan = start_turn(*c_.turn_planner, guard, world).plan;
  publisher_.sound_direction(rec, *refined, guard.rel());
  guard.wait_robot(robot::MotionPart::Turn, params_.turn_timeout_s);
}

void FearModule::run_trial(TrialContext& t) {
  TrialRecord& rec = t.rec;
  const TrialGuard guard(*robot_, t);
  std::mt19937_64 rng(rec.seed * 0x9E3779B97F4A7C15ULL + 7);
  // The sound's class, for per-sound fear classes: set by the hearing when it has one and by the
  // abort path (empty) so a waiting motion gives up; whichever comes first wins.
  OnceValue<std::string> sound_class;
  // Stage threads capture this frame by reference: emplaced, never moved.
  std::optional<StageThread<ArmReaction>> arms;
  std::optional<StageThread<Heard>> hearing;
  std::optional<LookStage> look;
  std::thread joints;
  const double detected_rel = guard.rel();

  try {
    set_state(TrialState::Triggered, rec.id);
    rec.timings.onset_to_detection_ms = std::max(0.0, detected_rel) * 1000.0;
    const auto pose = robot_->state();
    rec.onset_head_yaw_rad = pose.angles.count("HeadYaw") ? pose.angles.at("HeadYaw") : 0.0;
    rec.onset_body_yaw_rad = pose.angles.count("BodyYaw") ? pose.angles.at("BodyYaw") : 0.0;
    rec.world_azimuth_deg = util::wrap_degrees((rec.onset_head_yaw_rad + rec.onset_body_yaw_rad) * kDeg + rec.onset.azimuth_deg);

    // --- Reacting: the turn is the first command, before anything else is computed.
    const TurnStarted turn = start_turn(*c_.turn_planner, guard, rec.world_azimuth_deg);
    rec.turn_plan = turn.plan;
    rec.timings.onset_to_first_command_ms = turn.first_command_rel_s * 1000.0;
    set_state(TrialState::Reacting, rec.id);
    publisher_.trial_started(rec, guard.rel(), robot_->kind());
    publisher_.loud_sound(rec);
    joints = start_joint_sampler(t, *robot_, publisher_, params_.joint_event_hz);

    const auto policy = fear_class_policy();
    auto choose_class = [&, per_sound = policy.mode == FearClassPolicy::Mode::PerSound]() -> std::optional<std::string> {
      std::string heard_class;
      if (per_sound) {
        auto f = sound_class.future();
        while (f.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready)
          if (t.aborted()) return std::nullopt;
        heard_class = f.get();
      }
      return choose_fear_class(rng, heard_class);
    };
    arms.emplace([&, choose_class] {
      return react_with_arms({*c_.motion, *c_.retarget, rec.seed, choose_class,
                              [&](const ArmReaction& a) { publisher_.motion_planned(rec, a, guard.rel()); }},
                             guard);
    });
    hearing.emplace([&] {
      auto h = hear(*c_.classifier, guard, {params_.clip_timeout_s, params_.early});
      if (!h) return h;
      std::string clip_path;
      if (!params_.clip_dir.empty()) clip_path = write_clip_wav(params_.clip_dir, rec.id, h->clip.clip);
      publisher_.sound_classes(rec.id, *h, clip_path, guard.rel());
      sound_class.set(h->top_class());
      return h;
    });

    // --- Capturing: three views; each image goes to the detector while the head moves on.
    guard.wait_robot(robot::MotionPart::Turn, params_.turn_timeout_s);
    reaim_turn(t, guard);
    rec.timings.turn_ms = (guard.rel() - turn.first_command_rel_s) * 1000.0;
    set_state(TrialState::Capturing, rec.id);
    look.emplace(*c_.detector, guard);
    look->capture(rec.turn_plan, params_.turn_timeout_s, [&](const ViewRecord& v) { publisher_.frame(rec.id, v, guard.rel()); });
    rec.timings.capture_ms = look->capture_ms();

    // --- Deciding: the detections and the sound's classes, then Eq. 2.
    set_state(TrialState::Deciding, rec.id);
    look->collect([&](const ViewRecord& v, double ms) { publisher_.detections(rec, v, ms, guard.rel()); });
    rec.views = std::move(look->views());
    rec.timings.detection_ms = look->detection_ms();
    auto heard = hearing->join();
    guard.check();
    if (!heard) throw TrialAbort{t.abort_reason()};
    rec.class_names = heard->class_names;
    rec.class_probabilities = heard->probabilities;
    rec.clip_start_s = heard->clip.clip_start_s;
    rec.early_decision = heard->early;
    rec.timings.clip_wait_ms = heard->clip_wait_ms;
    rec.timings.classification_ms = heard->classification_ms;
    rec.clip = std::move(heard->clip.clip);

    const Decision decision = decide(*c_.scorer, rec.views, rec.class_names, rec.class_probabilities, rec.world_azimuth_deg,
                                     {params_.distance_scale_deg, params_.merge_bearing_deg});
    rec.observations = decision.observations;
    rec.pairs = decision.scores.pairs;
    rec.verdict = decision.scores.verdict;
    rec.sentence = decision.sentence;
    rec.timings.scoring_ms = decision.scoring_ms;
    rec.timings.onset_to_verdict_ms = guard.rel() * 1000.0;
    double detect_total = 0;
    for (double d : rec.timings.detection_ms) detect_total += std::max(0.0, d);
    rec.timings.verdict_compute_ms = rec.timings.onset_to_detection_ms + turn.plan_ms + detect_total +
                                     std::max(0.0, rec.timings.classification_ms) + rec.timings.scoring_ms;
    publisher_.scores_and_verdict(rec, guard.rel());

    // --- Speaking.
    guard.check();
    set_state(TrialState::Speaking, rec.id);
    const auto speak_wall = Clock::now();
    rec.speech = robot_->say(rec.sentence);
    rec.timings.speech_ms = ms_since(speak_wall);
    publisher_.speech(rec.id, *rec.speech, guard.rel());

    if (auto a = arms->join()) {
      rec.fear_class = a->fear_class;
      rec.timings.motion_generation_ms = a->motion_generation_ms;
      rec.timings.retarget_ms = a->retarget_ms;
      rec.timings.onset_to_arm_command_ms = a->onset_to_arm_command_ms;
      rec.human_motion = std::move(a->human);
      rec.joint_motion = std::move(a->joints);
    }
    if (params_.wait_arms_before_done) {
      // The generated motion can outlast any fixed timeout (a slow-down stretches it to 20 s and
      // more), so the allowance is counted from when the planned motion should have ended.
      double remaining_s = 0;
      if (rec.joint_motion)
        remaining_s = std::max(0.0, rec.timings.onset_to_arm_command_ms / 1000.0 + rec.joint_motion->duration_s() - guard.rel());
      guard.wait_robot(robot::MotionPart::Arms, remaining_s + params_.arms_timeout_s);
    }
  } catch (const TrialAbort& a) {
    rec.abort_reason = a.reason.empty() ? "aborted" : a.reason;
  } catch (const robot::RobotError& e) {
    rec.abort_reason = std::string("robot lost: ") + e.what();
  } catch (const std::exception& e) {
    rec.abort_reason = std::string("error: ") + e.what();
  }
  if (!rec.abort_reason.empty()) {
    t.abort(rec.abort_reason);  // stops the stage threads
    sound_class.set("");
    rec.abort_stage = state_name(state_.load());
    if (rec.abort_reason == "operator stop" || rec.abort_reason == "emergency stop" || rec.abort_reason == "timeout") {
      try {
        robot_->stop();
      } catch (const std::exception& e) {
        spdlog::warn("robot.stop() after abort: {}", e.what());
      }
    }
    // What the stages finished before the abort stays in the record.
    try {
      if (arms)
        if (auto a = arms->join()) rec.fear_class = a->fear_class;
    } catch (const std::exception&) {
    }
    try {
      if (hearing) hearing->join();
    } catch (const std::exception&) {
    }
  }
  look.reset();  // waits for detections still running
  finish(t);
  t.mark_finished();
  if (joints.joinable()) joints.join();
}

}  // namespace startle::pipeline
