// A trial stage running on its own thread (the arms' motion, the hearing): join() gives its
// result or rethrows what it threw, so the trial's sequence handles every stage's failure in
// one place. The destructor joins, so a trial that leaves early never leaks a running stage.
#pragma once
#include <exception>
#include <optional>
#include <thread>
#include <utility>

namespace startle::pipeline {

template <typename Result>
class StageThread {
 public:
  // `run` returns std::optional<Result>: nullopt when the trial was aborted before a result.
  template <typename Run>
  explicit StageThread(Run run)
      : thread_([this, run = std::move(run)]() mutable {
          try {
            result_ = run();
          } catch (...) {
            error_ = std::current_exception();
          }
        }) {}
  StageThread(const StageThread&) = delete;
  StageThread& operator=(const StageThread&) = delete;
  StageThread(StageThread&&) = delete;  // the thread holds `this`
  ~StageThread() { wait(); }

  void wait() {
    if (thread_.joinable()) thread_.join();
    done_ = true;
  }
  // Waits; rethrows the stage's exception (once); the result moves out (once).
  std::optional<Result> join() {
    wait();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    return std::exchange(result_, std::nullopt);
  }

 private:
  std::optional<Result> result_;
  std::exception_ptr error_;
  bool done_ = false;
  std::thread thread_;  // last: starts after the members it writes exist
};

}  // namespace startle::pipeline
