// UTC wall-clock stamps for ids and records, e.g. "20261213T172819Z" or "2026-12-13T17:28:19Z".
#pragma once

#include <chrono>
#include <ctime>
#include <string>

namespace startle {

inline constexpr const char* kUtcCompact = "%Y%m%dT%H%M%SZ";  // sorts by time, safe in file names
inline constexpr const char* kUtcIso = "%Y-%m-%dT%H:%M:%SZ";  // ISO 8601

// The current UTC time, formatted by strftime.
inline std::string utc_now(const char* strftime_format) {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  const std::size_t n = std::strftime(buf, sizeof buf, strftime_format, &tm);
  return std::string(buf, n);
}

}  // namespace startle
