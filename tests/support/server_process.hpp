// Starts the real `startle serve` as a child process on a free port (--port 0), waits for its
// "listening on http://HOST:PORT" line, and stops it with a signal (SIGTERM, or SIGKILL to test
// crash safety). Output goes to files in the test's scratch directory.
#pragma once
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/test_env.hpp"

namespace startle::test {

class ServerProcess {
 public:
  ServerProcess(const std::filesystem::path& dir, const std::vector<std::string>& extra_args,
                std::chrono::seconds timeout = std::chrono::seconds(60))
      : out_(dir / ("serve-" + std::to_string(++counter()) + ".out")), err_(out_.string() + ".err") {
    std::vector<std::string> args = {binary().string(), "serve", "--port", "0"};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      if (!std::freopen(out_.c_str(), "w", stdout) || !std::freopen(err_.c_str(), "w", stderr)) ::_exit(127);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (parse_listening_line(stdout_text())) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("startle serve exited early: " + stderr_text());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(SIGKILL);
    throw std::runtime_error("startle serve did not start listening: " + stderr_text());
  }

  ~ServerProcess() {
    if (pid_ > 0) kill(SIGKILL);
  }

  const std::string& host() const { return host_; }
  unsigned short port() const { return port_; }

  // Sends `sig` and waits for the process; returns its exit code (128+signal if killed).
  int kill(int sig, std::chrono::seconds timeout = std::chrono::seconds(30)) {
    if (pid_ <= 0) return exit_code_;
    ::kill(pid_, sig);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) != pid_) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return exit_code_;
  }

  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    return ::waitpid(pid_, &status, WNOHANG) == 0;
  }

  std::string stdout_text() const { return slurp(out_); }
  std::string stderr_text() const { return slurp(err_); }

 private:
  static int& counter() {
    static int c = 0;
    return c;
  }
  // Finds "listening on http://HOST:PORT" (a plain scan: <regex> costs this header's every
  // includer a second of compile time under the sanitizers).
  bool parse_listening_line(const std::string& text) {
    const std::string marker = "listening on http://";
    const auto at = text.find(marker);
    if (at == std::string::npos) return false;
    const auto host_begin = at + marker.size();
    const auto colon = text.find(':', host_begin);
    if (colon == std::string::npos) return false;
    std::size_t port_end = colon + 1;
    while (port_end < text.size() && std::isdigit(static_cast<unsigned char>(text[port_end]))) ++port_end;
    if (port_end == colon + 1) return false;
    host_ = text.substr(host_begin, colon - host_begin);
    port_ = static_cast<unsigned short>(std::stoi(text.substr(colon + 1, port_end - colon - 1)));
    return true;
  }
  static std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  std::filesystem::path out_, err_;
  pid_t pid_ = -1;
  int exit_code_ = -1;
  std::string host_;
  unsigned short port_ = 0;
};

}  // namespace startle::test
