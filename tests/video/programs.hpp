// Running the Debian programs the video tests check files with (ffmpeg, ffprobe, tesseract).
#pragma once
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace startle::test {

inline bool have_program(const std::string& name) { return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0; }

// What the shell command prints on stdout.
inline std::string run_capture(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  pclose(p);
  return out;
}

}  // namespace startle::test
