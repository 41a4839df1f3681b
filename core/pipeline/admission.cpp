#include "core/pipeline/admission.hpp"

#include <stdexcept>

namespace startle::pipeline {

TrialAdmission::TrialAdmission(AdmissionParams params, std::function<double()> robot_now,
                               std::function<std::string()> next_id, std::function<std::uint64_t()> next_seed)
    : params_(params), robot_now_(std::move(robot_now)), next_id_(std::move(next_id)), next_seed_(std::move(next_seed)) {}

void TrialAdmission::reserve(TrialRequest request) {
  {
    std::lock_guard lock(m_);
    if (running_ || reserved_) throw std::logic_error("a trial is already running");
    reserved_ = std::move(request);
  }
  cv_.notify_all();
}

void TrialAdmission::set_expect_after(const std::string& id, double t) {
  std::lock_guard lock(m_);
  if (reserved_ && reserved_->id == id) reserved_->expect_after_s = t;
}

void TrialAdmission::withdraw(const std::string& id) {
  std::lock_guard lock(m_);
  if (reserved_ && reserved_->id == id) reserved_.reset();
}

void TrialAdmission::cancel(Cancel why, bool drop_queue) {
  {
    std::lock_guard lock(m_);
    if (drop_queue) queued_.reset();
    if (reserved_ && reserved_->cancel == Cancel::None) reserved_->cancel = why;
  }
  cv_.notify_all();
}

OnsetDecision TrialAdmission::on_onset(const LoudSound& s, bool armed) {
  OnsetDecision d;
  {
    std::lock_guard lock(m_);
    auto room_request = [&] {
      TrialRequest r;
      r.id = next_id_();
      r.source = "room";
      r.seed = next_seed_();
      r.onset = s;
      return r;
    };
    if (reserved_ && !reserved_->onset && reserved_->cancel == Cancel::None && s.t0_s >= reserved_->expect_after_s) {
      reserved_->onset = s;
      d.outcome = OnsetDecision::Outcome::Heard;
    } else if (!running_ && !reserved_ && armed) {
      reserved_ = room_request();
      d.outcome = OnsetDecision::Outcome::Started;
    } else if (running_ && params_.queue_during_trial && armed && !queued_) {
      queued_ = room_request();
      d.outcome = OnsetDecision::Outcome::Queued;
    } else {
      d.reason = running_ ? "a trial is running" : (armed ? "a trial is starting" : "not armed");
      return d;
    }
  }
  cv_.notify_all();
  return d;
}

bool TrialAdmission::due_locked() const {
  if (stopping_) return true;
  if (reserved_) return reserved_->onset || reserved_->cancel != Cancel::None ||
                        robot_now_() > reserved_->expect_after_s + params_.onset_timeout_s;
  return queued_ && !running_;
}

std::optional<Admitted> TrialAdmission::next(Clock::duration wait) {
  std::unique_lock lock(m_);
  cv_.wait_for(lock, wait, [&] { return due_locked(); });
  if (std::exchange(stopping_, false)) return std::nullopt;  // woken to stop: the caller checks why
  if (running_) return std::nullopt;
  if (!reserved_ && queued_) reserved_ = std::exchange(queued_, std::nullopt);
  if (!reserved_ || !due_locked()) return std::nullopt;
  Admitted a;
  a.request = std::move(*reserved_);
  reserved_.reset();
  if (a.request.cancel != Cancel::None) a.not_started = cancel_reason(a.request.cancel);
  else if (!a.request.onset) a.not_started = "sound not detected";
  else running_ = true;
  return a;
}

void TrialAdmission::trial_ended() {
  {
    std::lock_guard lock(m_);
    running_ = false;
  }
  cv_.notify_all();
}

void TrialAdmission::stop_waiting() {
  {
    std::lock_guard lock(m_);
    stopping_ = true;
  }
  cv_.notify_all();
}

std::string TrialAdmission::reserved_id() const {
  std::lock_guard lock(m_);
  return reserved_ ? reserved_->id : "";
}

bool TrialAdmission::busy() const {
  std::lock_guard lock(m_);
  return running_ || reserved_.has_value();
}

}  // namespace startle::pipeline
