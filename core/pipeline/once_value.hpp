// A value that several threads may race to set, set once by whichever comes first.
// std::promise::set_value throws std::future_error on a second call, and in a trial the second
// caller is a worker thread with no handler above it: the process terminates. In a trial the
// sound class is published both by the hearing stage (the class it found) and by the abort path
// (an empty class, so a motion waiting for it can give up) — possibly at the same moment.
#pragma once
#include <atomic>
#include <future>
#include <utility>

namespace startle::pipeline {

template <typename T>
class OnceValue {
 public:
  OnceValue() : future_(promise_.get_future().share()) {}
  // True for the one call that set the value; later calls change nothing.
  bool set(T value) {
    if (claimed_.exchange(true)) return false;
    promise_.set_value(std::move(value));
    return true;
  }
  std::shared_future<T> future() const { return future_; }

 private:
  std::promise<T> promise_;
  std::shared_future<T> future_;
  std::atomic<bool> claimed_{false};
};

}  // namespace startle::pipeline
