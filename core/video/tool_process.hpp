// Runs a command-line tool (ffmpeg, ffprobe) to completion: stdin from /dev/null, stdout to a
// file (or discarded), stderr to a log whose end goes into the error when the tool fails.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace startle::video {

struct ToolRun {
  int exit_status = -1;  // -1: killed by a signal
  std::string log_tail;  // the last ~600 characters of stderr
  bool ok() const { return exit_status == 0; }
};

// The end of a tool's log (the last ~600 characters, trailing newlines dropped): what goes into
// an error message when the tool fails.
std::string log_tail_of(const std::filesystem::path& log);

// args[0] is the program (looked up on PATH unless it contains '/'). `scratch` receives the
// log (removed afterwards). VideoError only when the program cannot be started at all.
ToolRun run_tool(const std::vector<std::string>& args, const std::filesystem::path& scratch,
                 const std::filesystem::path& stdout_file = {});

}  // namespace startle::video
