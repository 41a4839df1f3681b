#include "core/video/ffmpeg_encoder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <vector>

#include "core/video/tool_process.hpp"
#include "core/video/video_error.hpp"

extern char** environ;

namespace startle::video {
namespace fs = std::filesystem;

std::string video_mime(const std::string& format) {
  if (format == "webm") return "video/webm";
  if (format == "mp4") return "video/mp4";
  throw VideoError("unknown video format '" + format + "' (webm or mp4)");
}

std::string video_extension(const std::string& format) {
  video_mime(format);
  return "." + format;
}

namespace {

std::vector<std::string> ffmpeg_args(const EncoderOptions& o, const fs::path& out, int w, int h, int fps,
                                     const fs::path& wav) {
  const std::string threads = std::to_string(o.threads);
  std::vector<std::string> a = {o.program, "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
                                "-f", "rawvideo", "-pix_fmt", "bgr24", "-s", std::to_string(w) + "x" + std::to_string(h),
                                "-r", std::to_string(fps), "-i", "pipe:0", "-i", wav.string(),
                                "-map", "0:v:0", "-map", "1:a:0", "-threads", threads};
  if (o.format == "webm") {
    // VP9 realtime mode: seconds, not minutes, for a trial on two cores.
    a.insert(a.end(), {"-c:v", "libvpx-vp9", "-deadline", "realtime", "-cpu-used", "8", "-row-mt", "1",
                       "-b:v", "0", "-crf", std::to_string(o.crf), "-pix_fmt", "yuv420p",
                       "-c:a", "libopus", "-b:a", "96k", "-ar", "48000", "-f", "webm"});
  } else {
    a.insert(a.end(), {"-c:v", "libx264", "-preset", "veryfast", "-crf", std::to_string(std::max(18, o.crf - 10)),
                       "-pix_fmt", "yuv420p", "-c:a", "aac", "-b:a", "128k", "-movflags", "+faststart", "-f", "mp4"});
  }
  a.push_back(out.string());
  return a;
}

// Writing to a pipe whose reader died raises SIGPIPE, which would kill the whole server: block
// it on this thread for the write and swallow a pending one, so the write fails with EPIPE.
ssize_t write_no_sigpipe(int fd, const void* data, std::size_t n) {
  sigset_t pipe_set, old;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
  const ssize_t r = ::write(fd, data, n);
  const int err = errno;
  // Linux raises SIGPIPE also for a partial write cut short by the reader's exit.
  if (r < 0 ? err == EPIPE : static_cast<std::size_t>(r) < n) {
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_set, nullptr, &zero) > 0) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  errno = err;
  return r;
}

}  // namespace

FfmpegEncoder::FfmpegEncoder(const EncoderOptions& options, const fs::path& out, int width, int height, int fps,
                             const fs::path& audio_wav)
    : options_(options), out_(out), width_(width), height_(height) {
  video_mime(options.format);
  if (options.threads < 1 || options.threads > 16) throw VideoError("encoder threads must be 1..16");
  if (fps < 1 || fps > 120) throw VideoError("fps must be 1..120");
  partial_ = out.parent_path() / (out.stem().string() + ".partial" + out.extension().string());
  log_ = out.parent_path() / (out.filename().string() + ".ffmpeg.log");
  const auto args = ffmpeg_args(options, partial_, width, height, fps, audio_wav);
  std::vector<char*> argv;
  for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);

  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw VideoError(std::string("cannot create a pipe to ffmpeg: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[0], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  const int rc = options.program.find('/') == std::string::npos
                     ? posix_spawnp(&pid_, options.program.c_str(), &actions, &attr, argv.data(), environ)
                     : posix_spawn(&pid_, options.program.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(pipe_fds[0]);
  if (rc != 0) {
    ::close(pipe_fds[1]);
    pid_ = -1;
    std::error_code ec;
    fs::remove(log_, ec);
    throw VideoError("cannot run the video encoder '" + options.program + "': " + std::strerror(rc) +
                     (rc == ENOENT ? " (install the Debian ffmpeg package or set video.ffmpeg)" : ""));
  }
  fd_ = pipe_fds[1];
}

FfmpegEncoder::~FfmpegEncoder() {
  if (fd_ >= 0) ::close(fd_);
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  std::error_code ec;
  fs::remove(partial_, ec);
  fs::remove(log_, ec);
}

std::string FfmpegEncoder::log_tail() const { return log_tail_of(log_); }

void FfmpegEncoder::fail(const std::string& what) {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  int status = 0;
  if (pid_ > 0) {
    // Give ffmpeg a moment to write its reason, then make sure it is gone.
    for (int i = 0; i < 50; ++i) {
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        break;
      }
      const timespec ms20{0, 20'000'000};
      nanosleep(&ms20, nullptr);
    }
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
      pid_ = -1;
    }
  }
  const std::string tail = log_tail();
  throw VideoError(what + (tail.empty() ? "" : ": " + tail));
}

void FfmpegEncoder::write(const cv::Mat& bgr) {
  if (fd_ < 0) throw VideoError("the encoder is closed");
  if (bgr.cols != width_ || bgr.rows != height_ || bgr.type() != CV_8UC3)
    throw VideoError("frame of the wrong size or type for the encoder");
  const cv::Mat frame = bgr.isContinuous() ? bgr : bgr.clone();
  const auto* p = frame.data;
  std::size_t left = frame.total() * frame.elemSize();
  while (left > 0) {
    const ssize_t n = write_no_sigpipe(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(std::string("ffmpeg stopped reading frames (") + std::strerror(errno) + ")");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ++frames_;
}

void FfmpegEncoder::finish() {
  if (fd_ < 0 && pid_ < 0) throw VideoError("the encoder already finished");
  ::close(fd_);
  fd_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0) {
    if (errno != EINTR) {
      pid_ = -1;
      throw VideoError("waiting for ffmpeg failed");
    }
  }
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string tail = log_tail();
    throw VideoError("ffmpeg failed (" +
                     (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                        : "signal " + std::to_string(WTERMSIG(status))) +
                     ")" + (tail.empty() ? "" : ": " + tail));
  }
  std::error_code ec;
  fs::rename(partial_, out_, ec);
  if (ec) throw VideoError("cannot move the video to " + out_.string() + ": " + ec.message());
}

}  // namespace startle::video
