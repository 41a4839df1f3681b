#include "core/pipeline/trial_context.hpp"

namespace startle::pipeline {

const char* cancel_reason(Cancel c) {
  switch (c) {
    case Cancel::None: return "";
    case Cancel::OperatorStop: return "operator stop";
    case Cancel::EmergencyStop: return "emergency stop";
    case Cancel::Shutdown: return "shutdown";
  }
  return "";
}

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
Clock::duration seconds(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

void TrialContext::abort(const std::string& reason) {
  {
    std::lock_guard lock(m_);
    if (!aborted_) reason_ = reason.empty() ? "aborted" : reason;
    aborted_ = true;
  }
  cv_.notify_all();
}

std::string TrialContext::abort_reason() const {
  std::lock_guard lock(m_);
  return reason_;
}

void TrialContext::add_clip(HearingEvent clip) {
  {
    std::lock_guard lock(m_);
    clips_.push_back(std::move(clip));
  }
  cv_.notify_all();
}

std::optional<HearingEvent> TrialContext::take_clip(Clock::time_point until) {
  std::unique_lock lock(m_);
  cv_.wait_until(lock, until, [&] { return !clips_.empty() || aborted_.load(); });
  if (clips_.empty() || aborted_) return std::nullopt;
  HearingEvent latest = std::move(clips_.back());
  clips_.clear();
  return latest;
}

void TrialContext::set_refined_direction(const LoudSound& direction) {
  {
    std::lock_guard lock(m_);
    refined_ = direction;
  }
  cv_.notify_all();
}

std::optional<LoudSound> TrialContext::wait_refined_direction(Clock::time_point until) {
  std::unique_lock lock(m_);
  cv_.wait_until(lock, until, [&] { return refined_.has_value() || aborted_.load(); });
  if (aborted_) return std::nullopt;
  return refined_;
}

void TrialContext::mark_finished() {
  {
    std::lock_guard lock(m_);
    finished_ = true;
  }
  cv_.notify_all();
}

void TrialContext::wait_while_running(Clock::duration period) {
  std::unique_lock lock(m_);
  cv_.wait_for(lock, period, [&] { return finished_.load(); });
}

void TrialGuard::check() const {
  if (trial_.aborted()) throw TrialAbort{trial_.abort_reason()};
  if (Clock::now() > trial_.deadline) throw TrialAbort{"timeout"};
  if (!robot_.connected()) throw TrialAbort{"robot lost: disconnected"};
}

void TrialGuard::wait_robot(robot::MotionPart part, double timeout_s) const {
  const auto until = Clock::now() + seconds(timeout_s);
  while (!robot_.wait(part, 0.05)) {
    check();
    if (Clock::now() > until) throw TrialAbort{"timeout waiting for the robot to move"};
  }
}

}  // namespace startle::pipeline
