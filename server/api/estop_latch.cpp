#include "server/api/estop_latch.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>

#include "core/util/utc_time.hpp"
#include "server/http/router.hpp"

namespace startle::server {
using nlohmann::json;
namespace fs = std::filesystem;

EstopLatch::EstopLatch(fs::path file) : file_(std::move(file)) {
  if (file_.empty()) return;
  std::ifstream in(file_);
  if (!in) return;
  std::stringstream ss;
  ss << in.rdbuf();
  const json j = json::parse(ss.str(), nullptr, false);
  // A latch file that cannot be read still means somebody pressed E-STOP: stay latched.
  const bool ok = j.is_object();
  latched_ = !ok || j.value("latched", true);
  if (!latched_) return;
  since_ = ok && j.contains("since") && j["since"].is_string() ? j["since"].get<std::string>() : "";
  reason_ = ok && j.contains("reason") && j["reason"].is_string() ? j["reason"].get<std::string>() : "emergency stop";
  source_ = ok && j.contains("source") && j["source"].is_string() ? j["source"].get<std::string>() : "";
  spdlog::warn("E-STOP is latched since {} (from {}): runs, triggers and arm are refused until POST /api/control/reset",
               since_.empty() ? "an earlier run" : since_, file_.string());
}

json EstopLatch::engage(const std::string& reason, const std::string& source) {
  json out;
  {
    std::lock_guard lock(mutex_);
    // The flag first: a command checking it from now on is refused, whatever happens below.
    latched_ = true;
    since_ = utc_now(kUtcIso);
    reason_ = reason.empty() ? "emergency stop" : reason;
    source_ = source;
    ++count_;
    try {
      save();
    } catch (const std::exception& e) {
      spdlog::error("E-STOP latched but not saved to {}: {}", file_.string(), e.what());
    }
  }
  out = to_json();
  spdlog::warn("E-STOP latched ({}, from {})", reason_, source);
  if (on_change_) on_change_(out);
  return out;
}

bool EstopLatch::reset(const std::string& source) {
  bool was = false;
  {
    std::lock_guard lock(mutex_);
    was = latched_.exchange(false);
    since_.clear();
    reason_.clear();
    source_.clear();
    std::error_code ec;
    if (!file_.empty()) fs::remove(file_, ec);
    if (ec) spdlog::error("E-STOP reset but {} could not be removed: {}", file_.string(), ec.message());
  }
  if (was) spdlog::warn("E-STOP reset (from {})", source);
  if (on_change_) on_change_(to_json());
  return was;
}

json EstopLatch::to_json() const {
  std::lock_guard lock(mutex_);
  const bool l = latched_.load();
  return {{"latched", l},
          {"since", l && !since_.empty() ? json(since_) : json(nullptr)},
          {"reason", l ? json(reason_) : json(nullptr)},
          {"source", l && !source_.empty() ? json(source_) : json(nullptr)},
          {"count", count_}};
}

void EstopLatch::require_released(const std::string& action) const {
  if (!latched_) return;
  json detail = to_json();
  detail["action"] = action;
  detail["reset"] = "POST /api/control/reset (operator token)";
  throw HttpError(http::status::locked, "E-STOP is latched: '" + action + "' is refused until an operator resets it",
                  std::move(detail));
}

void EstopLatch::save() const {
  if (file_.empty()) return;
  fs::create_directories(file_.parent_path());
  const fs::path tmp = file_.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << json{{"latched", true}, {"since", since_}, {"reason", reason_}, {"source", source_}}.dump(2) << "\n";
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, file_);
}

}  // namespace startle::server
