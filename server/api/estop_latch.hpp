// The server's E-STOP latch: once engaged, every command that could move the robot (run,
// trigger, arm) is refused with 423 until an operator resets it. Kept in <data_dir>/estop.json
// so that restarting the server does not clear it.
#pragma once
#include <atomic>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace startle::server {

class EstopLatch {
 public:
  // `file` empty: not persisted. `on_change` (optional) is called after engage/reset with to_json().
  explicit EstopLatch(std::filesystem::path file = {});

  // Latches (again); returns to_json(). Never throws for a failed save (the latch holds in memory).
  nlohmann::json engage(const std::string& reason, const std::string& source);
  // Releases the latch; returns whether it was latched.
  bool reset(const std::string& source);
  bool latched() const { return latched_.load(); }
  // {"latched": bool, "since": ISO time|null, "reason": …, "source": "rest"|"ws"|…, "count": n}
  nlohmann::json to_json() const;
  // Throws HttpError 423 {"error": "E-STOP is latched", "detail": {…, "action", "reset"}} when latched.
  void require_released(const std::string& action) const;

  void set_on_change(std::function<void(const nlohmann::json&)> f) { on_change_ = std::move(f); }

 private:
  void save() const;

  std::filesystem::path file_;
  std::atomic<bool> latched_{false};
  mutable std::mutex mutex_;
  std::string since_, reason_, source_;
  std::uint64_t count_ = 0;  // engagements since this server started
  std::function<void(const nlohmann::json&)> on_change_;
};

}  // namespace startle::server
