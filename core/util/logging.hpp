// Process-wide logging: levels and timestamps to stderr, optionally also to a file (spdlog).
#pragma once
#include <spdlog/spdlog.h>

#include <string>

namespace startle {

// level: trace|debug|info|warn|error|off. An empty file means stderr only.
void setup_logging(const std::string& level, const std::string& file = "");

}  // namespace startle
