// One running trial: the record the stages fill in, how it is cancelled, and the guard every
// stage's waits go through (abort, trial timeout, robot lost), so a stop or an e-stop is noticed
// within ~50 ms wherever the trial is.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_record.hpp"
#include "core/robot/robot.hpp"

namespace startle::pipeline {

using Clock = std::chrono::steady_clock;

// Why a trial (or a trial waiting for its sound) is called off by someone other than itself.
enum class Cancel { None, OperatorStop, EmergencyStop, Shutdown };
const char* cancel_reason(Cancel c);  // "operator stop" | "emergency stop" | "shutdown" | ""

// Thrown inside a trial to leave it through the Aborted path.
struct TrialAbort {
  std::string reason;
};

double ms_since(Clock::time_point t0);
Clock::duration seconds(double s);

class TrialContext {
 public:
  explicit TrialContext(TrialRecord record, double timeout_s)
      : rec(std::move(record)), deadline(Clock::now() + seconds(timeout_s)) {}

  TrialRecord rec;  // written by the trial's sequence; stage threads return results instead
  const Clock::time_point deadline;
  // false: the hearing will not localise this sound again (a manual trigger's own clip).
  bool hears_refined_direction = true;

  // The first reason wins; wakes every stage waiting on this trial.
  void abort(const std::string& reason);
  bool aborted() const { return aborted_; }
  std::string abort_reason() const;

  // The hearing's clips for this trial's onset: the early ones, then the full one.
  void add_clip(HearingEvent clip);
  // Waits for a clip not taken yet (until an abort or `until`) and takes the latest of them.
  std::optional<HearingEvent> take_clip(Clock::time_point until);

  // The hearing's second, longer look at this trial's sound (HearingEvent::Kind::Direction).
  void set_refined_direction(const LoudSound& direction);
  // Waits until it has come (returns it), the trial is aborted or `until` (nullopt).
  std::optional<LoudSound> wait_refined_direction(Clock::time_point until);

  // Set when the trial has ended (its record final); joins the joint sampler.
  void mark_finished();
  bool finished() const { return finished_; }
  // Sleeps up to `period` or until finished.
  void wait_while_running(Clock::duration period);

 private:
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::atomic<bool> aborted_{false}, finished_{false};
  std::string reason_;
  std::vector<HearingEvent> clips_;
  std::optional<LoudSound> refined_;
};

// The checks of one trial on one robot.
class TrialGuard {
 public:
  TrialGuard(robot::Robot& robot, TrialContext& trial) : robot_(robot), trial_(trial), t0_(trial.rec.onset.t0_s) {}
  double rel() const { return robot_.now_s() - t0_; }  // robot seconds since the onset
  // Throws TrialAbort on abort, timeout or a lost robot.
  void check() const;
  // Waits for a motion part in short slices, checking in between.
  void wait_robot(robot::MotionPart part, double timeout_s) const;
  robot::Robot& robot() const { return robot_; }
  TrialContext& trial() const { return trial_; }

 private:
  robot::Robot& robot_;
  TrialContext& trial_;
  double t0_;
};

}  // namespace startle::pipeline
