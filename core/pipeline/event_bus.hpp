// Fan-out of TrialEvents to subscribers (server streams, store, recorder). publish() never
// blocks on a subscriber: each subscriber gets its own queue drained by its own thread, so a
// slow consumer only delays itself.
#pragma once
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "core/pipeline/trial_event.hpp"

namespace startle::pipeline {

class EventBus {
 public:
  using Callback = std::function<void(const TrialEvent&)>;
  class Subscription;

  EventBus() = default;
  EventBus(const EventBus&) = delete;
  EventBus& operator=(const EventBus&) = delete;
  ~EventBus();

  // The callback runs on a dedicated thread, in publish order. Droppable events beyond
  // `max_queued_droppable` are discarded oldest-first; other events are never dropped.
  std::shared_ptr<Subscription> subscribe(Callback callback, std::size_t max_queued_droppable = 64);
  void unsubscribe(const std::shared_ptr<Subscription>& s);

  // Assigns seq and hands the event to every subscriber's queue; returns immediately.
  std::int64_t publish(TrialEvent event);

  // Blocks until every subscriber has processed everything published so far (tests, shutdown).
  void flush();

 private:
  std::mutex mutex_;
  std::vector<std::shared_ptr<Subscription>> subscribers_;
  std::atomic<std::int64_t> next_seq_{1};
};

class EventBus::Subscription {
 public:
  Subscription(Callback cb, std::size_t max_droppable);
  ~Subscription();
  void push(const TrialEvent& e);
  void flush();
  void stop();
  std::size_t dropped() const { return dropped_.load(); }

 private:
  void run();
  Callback callback_;
  std::size_t max_droppable_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::condition_variable idle_cv_;
  std::deque<TrialEvent> queue_;
  bool busy_ = false;
  bool stopping_ = false;
  std::atomic<std::size_t> dropped_{0};
  std::thread thread_;
};

}  // namespace startle::pipeline
