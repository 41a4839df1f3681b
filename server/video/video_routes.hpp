// REST routes for trial and survey videos, backed by a background VideoJobs worker; with
// video.capture = always, every trial_done on the bus queues that trial's video.
#pragma once
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "server/api/api_context.hpp"
#include "server/study/study_video_source.hpp"

namespace startle::server {

// The routes keep the worker alive; it stops (cancelling a running encode) when the router
// is destroyed. Returns how studies find their videos (trial and survey videos of this worker;
// it holds the worker too).
study::StudyVideoResolver add_video_routes(Router& r, ApiContext& ctx, pipeline::EventBus& bus, const config::Config& cfg);

}  // namespace startle::server
