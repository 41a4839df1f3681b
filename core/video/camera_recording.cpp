#include "core/video/camera_recording.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/audio/audio_io.hpp"
#include "core/video/scratch_file.hpp"
#include "core/video/tool_process.hpp"
#include "core/video/video_error.hpp"

namespace startle::video {
namespace fs = std::filesystem;

namespace {

// ffprobe lives next to ffmpeg (same Debian package): "ffmpeg" → "ffprobe", "/x/ffmpeg" → "/x/ffprobe".
std::string ffprobe_program(const std::string& ffmpeg) {
  const fs::path p(ffmpeg);
  if (ffmpeg.find('/') == std::string::npos) return "ffprobe";
  return (p.parent_path() / "ffprobe").string();
}

std::string seconds(double s) {
  std::ostringstream o;
  o.precision(6);
  o << std::fixed << s;
  return o.str();
}

std::string read_all(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path scratch_name(const fs::path& scratch, const std::string& stem, const std::string& ext) {
  static std::atomic<int> counter{0};
  return scratch / (".camera-" + stem + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ext);
}

}  // namespace

VideoProbe probe_video(const EncoderOptions& encoder, const fs::path& file, const fs::path& scratch) {
  ScratchFile out(scratch_name(scratch, "probe", ".json"));
  const auto r = run_tool({ffprobe_program(encoder.program), "-v", "error", "-show_entries",
                           "format=duration:stream=codec_type,width,height", "-of", "json", file.string()},
                          scratch, out.path());
  if (!r.ok()) throw VideoError("not a video ffmpeg can read" + (r.log_tail.empty() ? "" : ": " + r.log_tail));
  VideoProbe p;
  bool video = false;
  try {
    const auto j = nlohmann::json::parse(read_all(out.path()));
    for (const auto& s : j.value("streams", nlohmann::json::array())) {
      const std::string type = s.value("codec_type", "");
      if (type == "video" && !video) {
        video = true;
        p.width = s.value("width", 0);
        p.height = s.value("height", 0);
      }
      if (type == "audio") p.has_audio = true;
    }
    // MediaRecorder's WebM has no duration in its header: ffprobe then prints none.
    if (j.contains("format") && j["format"].contains("duration")) p.duration_s = std::stod(j["format"]["duration"].get<std::string>());
  } catch (const std::exception& e) {
    throw VideoError(std::string("cannot read ffprobe's answer: ") + e.what());
  }
  if (!video || p.width <= 0 || p.height <= 0) throw VideoError("the file has no video stream");
  return p;
}

VideoProbe trim_camera_recording(const EncoderOptions& encoder, const fs::path& in, const fs::path& out, double start_s,
                                 double duration_s, const fs::path& scratch) {
  if (!(std::isfinite(start_s) && start_s >= 0)) throw VideoError("the start must be a time ≥ 0 s");
  if (!(std::isfinite(duration_s) && duration_s > 0)) throw VideoError("the duration must be > 0 s");
  const fs::path partial = out.parent_path() / (out.stem().string() + ".partial.webm");
  ScratchFile cleanup(partial);
  // -ss after -i: ffmpeg decodes up to the start instead of seeking, exact on MediaRecorder's
  // files, whose WebM has no cues to seek with.
  const auto r = run_tool({encoder.program, "-hide_banner", "-nostdin", "-loglevel", "error", "-y", "-i", in.string(),
                           "-ss", seconds(start_s), "-t", seconds(duration_s), "-map", "0:v:0", "-map", "0:a:0?",
                           "-threads", std::to_string(encoder.threads), "-c:v", "libvpx-vp9", "-deadline", "realtime",
                           "-cpu-used", "8", "-row-mt", "1", "-b:v", "0", "-crf", std::to_string(encoder.crf),
                           "-pix_fmt", "yuv420p", "-c:a", "libopus", "-b:a", "96k", "-ar", "48000", "-f", "webm",
                           partial.string()},
                          scratch);
  if (!r.ok()) throw VideoError("not a video ffmpeg can read" + (r.log_tail.empty() ? "" : ": " + r.log_tail));
  std::error_code ec;
  if (!fs::is_regular_file(partial, ec) || fs::file_size(partial, ec) == 0)
    throw VideoError("the recording holds no video from " + seconds(start_s) + " s");
  // A start past the end still gives ffmpeg success and a file of headers only, which ffprobe
  // cannot read: either way the span held nothing.
  VideoProbe p;
  try {
    p = probe_video(encoder, partial, scratch);
  } catch (const VideoError&) {
    p.duration_s = 0;
  }
  if (!(p.duration_s > 0)) throw VideoError("the recording holds no video from " + seconds(start_s) + " s");
  fs::rename(partial, out, ec);
  if (ec) throw VideoError("cannot store the camera video: " + ec.message());
  cleanup.release();
  return p;
}

std::optional<audio::AudioClip> camera_audio(const EncoderOptions& encoder, const fs::path& file, int rate,
                                             const fs::path& scratch) {
  if (!probe_video(encoder, file, scratch).has_audio) return std::nullopt;
  ScratchFile wav(scratch_name(scratch, "audio", ".wav"));
  const auto r = run_tool({encoder.program, "-hide_banner", "-nostdin", "-loglevel", "error", "-y", "-i", file.string(),
                           "-vn", "-ac", "1", "-ar", std::to_string(rate), "-c:a", "pcm_s16le", "-f", "wav", wav.path().string()},
                          scratch);
  if (!r.ok()) throw VideoError("cannot read the camera video's sound" + (r.log_tail.empty() ? "" : ": " + r.log_tail));
  return audio::read_audio(wav.path());
}

CameraFrames::CameraFrames(const fs::path& file, int width, int height) : width_(width), height_(height) {
  if (!capture_.open(file.string(), cv::CAP_FFMPEG)) throw VideoError("cannot open the camera video " + file.filename().string());
  has_next_ = read_next();
  if (!has_next_) throw VideoError("the camera video " + file.filename().string() + " has no frames");
}

bool CameraFrames::read_next() {
  cv::Mat frame;
  if (!capture_.read(frame) || frame.empty()) return false;
  next_t_ = capture_.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
  // Letterbox: scale to fit, centre on black.
  next_ = cv::Mat::zeros(height_, width_, CV_8UC3);
  const double scale = std::min(static_cast<double>(width_) / frame.cols, static_cast<double>(height_) / frame.rows);
  const int w = std::max(1, static_cast<int>(std::lround(frame.cols * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(frame.rows * scale)));
  cv::Mat scaled;
  cv::resize(frame, scaled, {w, h}, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (scaled.channels() == 1) cv::cvtColor(scaled, scaled, cv::COLOR_GRAY2BGR);
  scaled.copyTo(next_(cv::Rect((width_ - w) / 2, (height_ - h) / 2, w, h)));
  return true;
}

cv::Mat CameraFrames::at(double t_s) {
  while (has_next_ && next_t_ <= t_s + 1e-6) {
    current_ = next_;
    has_next_ = read_next();
  }
  if (current_.empty()) return cv::Mat::zeros(height_, width_, CV_8UC3);
  return current_;
}

}  // namespace startle::video
