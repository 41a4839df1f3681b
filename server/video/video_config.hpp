// The `video` config section (config/schema/video.schema.json) as core/video's plain params.
#pragma once
#include <string>

#include "core/config/config_loader.hpp"
#include "core/video/trial_video.hpp"

namespace startle::server {

struct VideoSettings {
  std::string capture = "on_request";  // off | on_request | always
  video::VideoParams params;
};

// Scenario sounds are looked up in scenarios.dir and <data_dir>/scenarios (uploads).
VideoSettings video_settings(const config::Config& cfg);

}  // namespace startle::server
