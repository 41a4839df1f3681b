// Trial videos: a stored trial rendered at a fixed frame rate over its real duration (onset to
// done) with its sound track, encoded by ffmpeg and stored as the trial's `video` media; and the
// survey video: several trials in one file, each after a title card.
#pragma once
#include <atomic>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/store/store.hpp"
#include "core/video/ffmpeg_encoder.hpp"
#include "core/video/stimulus_renderer.hpp"

namespace startle::video {

// analysis: the robot's camera view with boxes, arm drawing and captions (frame_renderer);
// stimulus: the rendered robot only, no text (stimulus_renderer), at the stimulus size and rate.
enum class VideoStyle { analysis, stimulus };
std::string video_style_name(VideoStyle style);
VideoStyle parse_video_style(const std::string& name);  // VideoError for another name

// What a survey video shows of each trial: the rendering (of the style), or the trial's webcam
// recording (camera.webm, core/video/camera_recording.hpp) at the style's size, with its sound.
enum class VideoSource { render, camera };
std::string video_source_name(VideoSource source);
VideoSource parse_video_source(const std::string& name);  // VideoError for another name

struct VideoParams {
  VideoStyle style = VideoStyle::analysis;
  int fps = 25;                     // analysis style
  int width = 640, height = 480;    // analysis style
  StimulusOptions stimulus;         // stimulus style: its own size, rate and camera
  VideoSource source = VideoSource::render;  // survey videos
  int audio_rate = 48000;
  double title_card_s = 2.5;        // survey video: per trial
  double max_trial_s = 300;         // longer stored trials are refused (absurd sizes)
  EncoderOptions encoder;
  std::vector<std::filesystem::path> scenario_dirs;  // to find a scenario trial's sound
  std::filesystem::path nao_model;  // empty: the built-in NAO model
  const std::atomic<bool>* cancel = nullptr;  // set: rendering stops with a VideoError
  std::function<void(double)> on_progress;    // set: told the share of frames written (0..1)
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
  std::string style;
  int width = 0, height = 0, fps = 0;
  nlohmann::json to_json() const;
};

// Renders `trial_id` into `out` (format from params.encoder.format). VideoError on bad input.
VideoResult render_trial_video(store::Store& store, const std::string& trial_id, const std::filesystem::path& out,
                               const VideoParams& params);
// The trial media name of a style's video: "video.webm" / "stimulus.mp4" …
std::string trial_video_media_name(const VideoParams& params);
// Stores the finished work file `made` as the trial's media `name` (kind "video") and removes
// it, also when storing fails.
store::MediaInfo store_video_media(store::Store& store, const std::string& trial_id, const std::string& name,
                                   const std::string& mime, const std::filesystem::path& made);
// Renders and stores it as the trial's media trial_video_media_name() (kind "video").
VideoResult make_trial_video(store::Store& store, const std::string& trial_id, const VideoParams& params);

// One video of `trial_ids` in order, each after a title card (`titles[i]`, default "Trial i+1"
// with the scenario below it). In the stimulus style cards come only with `titles` and show only
// the given text: nothing names the scenario or a class.
VideoResult render_survey_video(store::Store& store, const std::vector<std::string>& trial_ids,
                                const std::vector<std::string>& titles, const std::filesystem::path& out,
                                const VideoParams& params);

}  // namespace startle::video
