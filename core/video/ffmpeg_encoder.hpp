// Encodes raw BGR frames (piped to the Debian ffmpeg program's stdin) plus a WAV sound track to
// WebM (VP9 + Opus) or MP4 (H.264 + AAC, faststart), with fast settings for small machines.
// A missing or failing ffmpeg becomes a VideoError carrying the end of ffmpeg's log.
#pragma once
#include <sys/types.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

namespace startle::video {

struct EncoderOptions {
  std::string program = "ffmpeg";  // looked up on PATH unless it contains a '/'
  std::string format = "webm";     // webm | mp4
  int threads = 2;
  int crf = 34;                    // quality (lower = better, bigger)
};

// The MIME type and file extension ("video/webm", ".webm") of a format; VideoError if unknown.
std::string video_mime(const std::string& format);
std::string video_extension(const std::string& format);

class FfmpegEncoder {
 public:
  // Starts ffmpeg writing `out` (a temporary name is used until finish() succeeds).
  FfmpegEncoder(const EncoderOptions& options, const std::filesystem::path& out, int width, int height, int fps,
                const std::filesystem::path& audio_wav);
  ~FfmpegEncoder();  // kills an unfinished ffmpeg and removes its partial output
  FfmpegEncoder(const FfmpegEncoder&) = delete;
  FfmpegEncoder& operator=(const FfmpegEncoder&) = delete;

  void write(const cv::Mat& bgr);  // must be width × height CV_8UC3
  void finish();                   // closes the pipe, waits, checks the exit status, renames
  int frames_written() const { return frames_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  std::string log_tail() const;

  EncoderOptions options_;
  std::filesystem::path out_, partial_, log_;
  int width_, height_;
  int fd_ = -1;
  pid_t pid_ = -1;
  int frames_ = 0;
};

}  // namespace startle::video
