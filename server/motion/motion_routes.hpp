// REST routes for recorded demonstrations (/api/motion/demonstrations) and retraining a fear
// class's motion network from them (/api/motion/retrain).
#pragma once
#include "core/config/config_loader.hpp"
#include "server/api/api_context.hpp"

namespace startle::server {

// The routes keep the dataset and the retraining worker alive; a running job is cancelled
// when the router is destroyed.
void add_motion_routes(Router& r, ApiContext& ctx, const config::Config& cfg);

}  // namespace startle::server
