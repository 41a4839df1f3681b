// Admission: which sound starts the next trial. A scenario or an operator trigger reserves the
// next trial and waits for its sound to be heard (after it was played); a trigger on NAO brings
// its onset along; a loud sound from the room starts a trial when armed. A sound during a trial
// is ignored (logged) or, with `queue`, one waits for the running trial to end.
#pragma once
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "core/pipeline/ports.hpp"
#include "core/pipeline/trial_context.hpp"

namespace startle::pipeline {

struct TrialRequest {
  std::string id, scenario, source, expected;  // source: "scenario" | "trigger" | "room"
  std::uint64_t seed = 0;
  std::optional<LoudSound> onset;        // known (manual trigger, room) or still to be heard
  std::optional<audio::AudioClip> clip;  // manual trigger: the clip itself
  std::optional<double> true_azimuth_deg;
  double expect_after_s = 0;             // a played sound: its onset comes after this robot time
  Cancel cancel = Cancel::None;
};

struct Admitted {
  TrialRequest request;
  // Empty: run the trial. Otherwise it never began and ends aborted with this reason
  // ("sound not detected" or the cancel reason).
  std::string not_started;
};

struct OnsetDecision {
  enum class Outcome { Heard, Started, Queued, Ignored } outcome = Outcome::Ignored;
  std::string reason;  // Ignored: "a trial is running" | "a trial is starting" | "not armed"
};

struct AdmissionParams {
  double onset_timeout_s = 3;       // a played sound must be heard within this
  bool queue_during_trial = false;  // "queue": one sound during a trial starts the next
};

class TrialAdmission {
 public:
  TrialAdmission(AdmissionParams params, std::function<double()> robot_now, std::function<std::string()> next_id,
                 std::function<std::uint64_t()> next_seed);

  // Reserves the next trial. Throws std::logic_error while a trial runs or one is reserved.
  void reserve(TrialRequest request);
  void set_expect_after(const std::string& id, double robot_time_s);
  void withdraw(const std::string& id);  // the reserved sound could not be played
  // Calls off the reserved trial (ends as not started); `drop_queue` also forgets a queued one.
  void cancel(Cancel why, bool drop_queue);

  OnsetDecision on_onset(const LoudSound& sound, bool armed);

  // The next trial to run (its onset known) or to record as never started; nullopt when
  // nothing is due within `wait` or after stop_waiting(). A trial to run counts as running
  // until trial_ended().
  std::optional<Admitted> next(Clock::duration wait);
  void trial_ended();
  void stop_waiting();  // wakes a waiting next() (it returns nullopt once)

  std::string reserved_id() const;  // "" when none
  bool busy() const;                // a trial runs or is reserved

 private:
  bool due_locked() const;

  AdmissionParams params_;
  std::function<double()> robot_now_;
  std::function<std::string()> next_id_;
  std::function<std::uint64_t()> next_seed_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::optional<TrialRequest> reserved_, queued_;
  bool running_ = false, stopping_ = false;
};

}  // namespace startle::pipeline
