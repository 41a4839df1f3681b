#include "core/video/tool_process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/video/video_error.hpp"

extern char** environ;

namespace startle::video {
namespace fs = std::filesystem;

std::string log_tail_of(const fs::path& log) {
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  if (s.size() > 600) s = "…" + s.substr(s.size() - 600);
  return s;
}

ToolRun run_tool(const std::vector<std::string>& args, const fs::path& scratch, const fs::path& stdout_file) {
  if (args.empty()) throw VideoError("no tool to run");
  static std::atomic<int> counter{0};
  std::error_code made;
  fs::create_directories(scratch, made);
  const fs::path log = scratch / (".tool-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".log");
  std::vector<char*> argv;
  for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  const std::string out = stdout_file.empty() ? std::string("/dev/null") : stdout_file.string();

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const std::string& program = args[0];
  const int rc = program.find('/') == std::string::npos
                     ? posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ)
                     : posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  std::error_code ec;
  if (rc != 0) {
    fs::remove(log, ec);
    throw VideoError("cannot run '" + program + "': " + std::strerror(rc) +
                     (rc == ENOENT ? " (install the Debian ffmpeg package or set video.ffmpeg)" : ""));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      fs::remove(log, ec);
      throw VideoError("waiting for '" + program + "' failed");
    }
  }
  ToolRun r;
  r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.log_tail = log_tail_of(log);
  fs::remove(log, ec);
  return r;
}

}  // namespace startle::video
