// A webcam recording of a trial (the dashboard's "record camera" toggle, for a real NAO filmed
// by the experimenter): the browser uploads what it recorded around the trial; startle keeps
// [start_s, start_s + duration_s) of it — from 1 s before the sound's onset to the trial's end —
// re-encoded by ffmpeg as WebM (VP9 + Opus), stored as the trial's camera.webm. Survey videos and
// study videos can show it instead of the rendering (source "camera").
#pragma once
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <optional>

#include "core/audio/audio_clip.hpp"
#include "core/video/ffmpeg_encoder.hpp"

namespace startle::video {

inline constexpr const char* kCameraMediaName = "camera.webm";

struct VideoProbe {
  double duration_s = 0;
  int width = 0, height = 0;
  bool has_audio = false;
};

// ffprobe (next to encoder.program) on `file`; VideoError when it is not a video ffmpeg reads.
VideoProbe probe_video(const EncoderOptions& encoder, const std::filesystem::path& file,
                       const std::filesystem::path& scratch);

// Writes [start_s, start_s + duration_s) of `in` to `out` (WebM). VideoError when `in` is not a
// video, or that span holds no frame; `out` is then untouched.
VideoProbe trim_camera_recording(const EncoderOptions& encoder, const std::filesystem::path& in,
                                 const std::filesystem::path& out, double start_s, double duration_s,
                                 const std::filesystem::path& scratch);

// The recording's sound as a mono clip at `rate`; nullopt when it has no sound track.
std::optional<audio::AudioClip> camera_audio(const EncoderOptions& encoder, const std::filesystem::path& file, int rate,
                                             const std::filesystem::path& scratch);

// The recording's frames at any time, letterboxed (black bars, aspect kept) into width × height.
class CameraFrames {
 public:
  CameraFrames(const std::filesystem::path& file, int width, int height);  // VideoError if unreadable
  // The frame shown at `t_s` (times must not decrease between calls); black before the first.
  cv::Mat at(double t_s);

 private:
  bool read_next();
  cv::VideoCapture capture_;
  int width_, height_;
  cv::Mat current_, next_;
  double next_t_ = 0;
  bool has_next_ = false;
};

}  // namespace startle::video
