// The one place a TrialEvent becomes JSON: its payload as the `data` the WebSocket streams and
// the store keeps (field list: core/pipeline/EVENTS.md). Core publishes typed payloads only.
#pragma once
#include <nlohmann/json.hpp>

#include "core/pipeline/trial_event.hpp"

namespace startle::server {

// The payload's fields (an empty object for an event without a payload).
nlohmann::json event_data(const pipeline::TrialEvent& e);

}  // namespace startle::server
