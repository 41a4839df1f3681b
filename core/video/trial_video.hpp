// Trial videos: a stored trial rendered at a fixed frame rate over its real duration (onset to
// done) with its sound track, encoded by ffmpeg and stored as the trial's `video` media; and the
// survey video: several trials in one file, each after a title card.
#pragma once
#include <atomic>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/store/store.hpp"
#include "core/video/ffmpeg_encoder.hpp"

namespace startle::video {

struct VideoParams {
  int fps = 25;
  int width = 640, height = 480;
  int audio_rate = 48000;
  double title_card_s = 2.5;        // survey video: per trial
  double max_trial_s = 300;         // longer stored trials are refused (absurd sizes)
  EncoderOptions encoder;
  std::vector<std::filesystem::path> scenario_dirs;  // to find a scenario trial's sound
  std::filesystem::path nao_model;  // empty: the built-in NAO model
  const std::atomic<bool>* cancel = nullptr;  // set: rendering stops with a VideoError
};

// Frames for `duration_s` at `fps`: the video lasts frames / fps, within half a frame of it.
int frame_count(double duration_s, int fps);

struct VideoResult {
  std::filesystem::path file;
  std::string mime;
  double duration_s = 0;       // frames / fps
  double trial_duration_s = 0; // sum over trials (without title cards)
  int frames = 0;
  double encode_s = 0;         // wall time of rendering + encoding
  std::string sound_origin, speech_origin;  // of the (last) trial
  nlohmann::json to_json() const;
};

// Renders `trial_id` into `out` (format from params.encoder.format). VideoError on bad input.
VideoResult render_trial_video(store::Store& store, const std::string& trial_id, const std::filesystem::path& out,
                               const VideoParams& params);
// Renders and stores it as the trial's media "video.webm" / "video.mp4" (kind "video").
VideoResult make_trial_video(store::Store& store, const std::string& trial_id, const VideoParams& params);

// One video of `trial_ids` in order, each after a title card (`titles[i]`, default "Trial i+1").
VideoResult render_survey_video(store::Store& store, const std::vector<std::string>& trial_ids,
                                const std::vector<std::string>& titles, const std::filesystem::path& out,
                                const VideoParams& params);

}  // namespace startle::video
