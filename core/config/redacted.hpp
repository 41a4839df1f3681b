// A config fit to show (GET /api/config, `startle config show`): secrets become "(set)".
#pragma once
#include <nlohmann/json.hpp>

namespace startle::config {

// A copy of a config's root with server.operator_token replaced by "(set)" when it is set.
nlohmann::json redacted(const nlohmann::json& root);

}  // namespace startle::config
