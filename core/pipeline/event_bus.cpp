#include "core/pipeline/event_bus.hpp"

#include <algorithm>
#include <spdlog/spdlog.h>

namespace startle::pipeline {

EventBus::~EventBus() {
  std::vector<std::shared_ptr<Subscription>> subs;
  {
    std::lock_guard lock(mutex_);
    subs.swap(subscribers_);
  }
  for (auto& s : subs) s->stop();
}

std::shared_ptr<EventBus::Subscription> EventBus::subscribe(Callback callback, std::size_t max_queued_droppable) {
  auto s = std::make_shared<Subscription>(std::move(callback), max_queued_droppable);
  std::lock_guard lock(mutex_);
  subscribers_.push_back(s);
  return s;
}

void EventBus::unsubscribe(const std::shared_ptr<Subscription>& s) {
  {
    std::lock_guard lock(mutex_);
    subscribers_.erase(std::remove(subscribers_.begin(), subscribers_.end(), s), subscribers_.end());
  }
  s->stop();
}

std::int64_t EventBus::publish(TrialEvent event) {
  std::lock_guard lock(mutex_);  // one lock keeps seq order equal to queue order for everyone
  event.seq = next_seq_++;
  for (auto& s : subscribers_) s->push(event);
  return event.seq;
}

void EventBus::flush() {
  std::vector<std::shared_ptr<Subscription>> subs;
  {
    std::lock_guard lock(mutex_);
    subs = subscribers_;
  }
  for (auto& s : subs) s->flush();
}

EventBus::Subscription::Subscription(Callback cb, std::size_t max_droppable)
    : callback_(std::move(cb)), max_droppable_(max_droppable), thread_([this] { run(); }) {}

EventBus::Subscription::~Subscription() { stop(); }

void EventBus::Subscription::push(const TrialEvent& e) {
  std::lock_guard lock(mutex_);
  if (stopping_) return;
  if (e.droppable()) {
    const auto n = std::count_if(queue_.begin(), queue_.end(), [](const TrialEvent& q) { return q.droppable(); });
    if (static_cast<std::size_t>(n) >= max_droppable_) {
      auto oldest = std::find_if(queue_.begin(), queue_.end(), [](const TrialEvent& q) { return q.droppable(); });
      queue_.erase(oldest);
      ++dropped_;
    }
  }
  queue_.push_back(e);
  cv_.notify_one();
}

void EventBus::Subscription::flush() {
  std::unique_lock lock(mutex_);
  idle_cv_.wait(lock, [this] { return (queue_.empty() && !busy_) || stopping_; });
}

void EventBus::Subscription::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  idle_cv_.notify_all();
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
}

void EventBus::Subscription::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_) break;
    TrialEvent e = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    try {
      callback_(e);
    } catch (const std::exception& ex) {
      spdlog::error("event subscriber failed on {}: {}", e.type, ex.what());
    }
    lock.lock();
    busy_ = false;
    if (queue_.empty()) idle_cv_.notify_all();
  }
  idle_cv_.notify_all();
}

}  // namespace startle::pipeline
