#include "core/robot/espeak.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

extern char** environ;

namespace startle::robot {
namespace {
std::uint32_t le32(const unsigned char* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24); }
std::uint16_t le16(const unsigned char* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
}  // namespace

double render_speech(const std::string& text, const std::filesystem::path& wav, const EspeakOptions& options) {
  if (text.empty()) throw std::runtime_error("nothing to say");
  if (text.size() > 2000) throw std::runtime_error("speech text too long");
  std::filesystem::create_directories(wav.parent_path().empty() ? "." : wav.parent_path());
  std::vector<std::string> args = {options.program, "-v", options.voice, "-s", std::to_string(options.words_per_minute),
                                   "-w", wav.string(), "--", text};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, options.program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot run " + options.program + ": " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waiting for " + options.program + " failed");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(options.program + " failed (status " + std::to_string(status) + ")");
  return wav_duration_s(wav);
}

double wav_duration_s(const std::filesystem::path& wav) {
  std::ifstream in(wav, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + wav.string());
  unsigned char head[12];
  if (!in.read(reinterpret_cast<char*>(head), 12) || std::memcmp(head, "RIFF", 4) || std::memcmp(head + 8, "WAVE", 4))
    throw std::runtime_error(wav.string() + ": not a RIFF/WAVE file");
  std::uint32_t rate = 0, block_align = 0;
  for (int chunks = 0; chunks < 64; ++chunks) {
    unsigned char ch[8];
    if (!in.read(reinterpret_cast<char*>(ch), 8)) break;
    const std::uint32_t size = le32(ch + 4);
    if (!std::memcmp(ch, "fmt ", 4)) {
      if (size < 16 || size > 1024) throw std::runtime_error(wav.string() + ": bad fmt chunk");
      std::vector<unsigned char> fmt(size);
      if (!in.read(reinterpret_cast<char*>(fmt.data()), size)) break;
      rate = le32(fmt.data() + 4);
      block_align = le16(fmt.data() + 12);
    } else if (!std::memcmp(ch, "data", 4)) {
      if (!rate || !block_align) throw std::runtime_error(wav.string() + ": data before fmt");
      // espeak-ng writing to a file fixes the size afterwards; a 0xFFFFFFFF size means "to the end".
      std::uint64_t bytes = size;
      const auto here = in.tellg();
      in.seekg(0, std::ios::end);
      const std::uint64_t available = static_cast<std::uint64_t>(in.tellg() - here);
      if (bytes > available) bytes = available;
      return static_cast<double>(bytes / block_align) / rate;
    } else {
      in.seekg(size + (size & 1), std::ios::cur);
    }
  }
  throw std::runtime_error(wav.string() + ": no data chunk");
}

}  // namespace startle::robot
