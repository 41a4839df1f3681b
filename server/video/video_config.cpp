#include "server/video/video_config.hpp"

#include "core/video/video_error.hpp"

namespace startle::server {

VideoSettings video_settings(const config::Config& cfg) {
  const auto& v = cfg.at("video");
  VideoSettings s;
  s.capture = v.at("capture").get<std::string>();
  auto& p = s.params;
  p.fps = v.at("fps").get<int>();
  p.width = v.at("width").get<int>();
  p.height = v.at("height").get<int>();
  if (p.width % 2 || p.height % 2) throw video::VideoError("video.width and video.height must be even");
  p.title_card_s = v.at("title_card_s").get<double>();
  const auto& st = v.at("stimulus");
  p.stimulus.width = st.at("width").get<int>();
  p.stimulus.height = st.at("height").get<int>();
  if (p.stimulus.width % 2 || p.stimulus.height % 2) throw video::VideoError("video.stimulus.width and height must be even");
  p.stimulus.fps = st.at("fps").get<int>();
  const auto& cam = st.at("camera");
  p.stimulus.camera_azimuth_deg = cam.at("azimuth_deg").get<double>();
  p.stimulus.camera_elevation_deg = cam.at("elevation_deg").get<double>();
  p.stimulus.camera_distance_m = cam.at("distance_m").get<double>();
  p.stimulus.camera_fov_deg = cam.at("fov_deg").get<double>();
  p.max_trial_s = v.at("max_trial_s").get<double>();
  p.encoder.program = v.at("ffmpeg").get<std::string>();
  p.encoder.format = v.at("format").get<std::string>();
  p.encoder.threads = v.at("threads").get<int>();
  p.encoder.crf = v.at("crf").get<int>();
  p.scenario_dirs.push_back(cfg.at("scenarios.dir").get<std::string>());
  p.scenario_dirs.push_back(std::filesystem::path(cfg.at("server.data_dir").get<std::string>()) / "scenarios");
  p.nao_model = cfg.at("kinematics.model_file").get<std::string>();
  return s;
}

}  // namespace startle::server
