#include "tests/fuzz/fuzz_util.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace startle::fuzz {
namespace fs = std::filesystem;

namespace {

std::string g_scratch_path;
void remove_scratch() {
  if (g_scratch_path.empty()) return;
  std::error_code ec;
  fs::remove_all(g_scratch_path, ec);
}

}  // namespace

const fs::path& scratch_dir() {
  static const fs::path dir = [] {
    const char* base = std::getenv("STARTLE_FUZZ_TMP");
    fs::path root = fs::absolute(base && *base ? fs::path(base) : fs::temp_directory_path());
    fs::path d = root / ("startle-fuzz-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    g_scratch_path = d.string();
    std::atexit(remove_scratch);
    return d;
  }();
  return dir;
}

void finding(std::string_view what, std::string_view detail) {
  std::fprintf(stderr, "\n==FUZZ FINDING== %.*s\n", static_cast<int>(what.size()), what.data());
  if (!detail.empty()) {
    const auto n = std::min<std::size_t>(detail.size(), 2000);
    std::fprintf(stderr, "%.*s\n", static_cast<int>(n), detail.data());
  }
  std::fflush(stderr);
  std::abort();
}

namespace {

class FindingSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit FindingSink(bool abort_on_error) : abort_(abort_on_error) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (msg.level < spdlog::level::err) return;
    const std::string text(msg.payload.data(), msg.payload.size());
    if (abort_) finding("the server logged an error (an exception reached one of its guards)", text);
    std::fprintf(stderr, "fuzz: server error: %s\n", text.c_str());
  }
  void flush_() override {}

 private:
  bool abort_;
};

bool env_flag(const char* name, bool fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  return std::string(v) != "0";
}

}  // namespace

void server_errors_are_findings() {
  const bool log = env_flag("STARTLE_FUZZ_LOG", false);
  std::vector<spdlog::sink_ptr> sinks{std::make_shared<FindingSink>(env_flag("STARTLE_FUZZ_ERRORS_ARE_FINDINGS", true))};
  if (log) sinks.push_back(std::make_shared<spdlog::sinks::stderr_sink_mt>());
  auto logger = std::make_shared<spdlog::logger>("startle", sinks.begin(), sinks.end());
  logger->set_level(log ? spdlog::level::debug : spdlog::level::err);
  spdlog::set_default_logger(logger);
}

void quiet_logs() {
  const char* v = std::getenv("STARTLE_FUZZ_LOG");
  spdlog::set_level(v && *v ? spdlog::level::debug : spdlog::level::off);
}

Connection::Connection(unsigned short port) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) finding("socket() failed", std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  int rc;
  do rc = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  while (rc != 0 && errno == EINTR);
  if (rc != 0) finding("cannot connect to the fuzzed server", std::strerror(errno));
  const linger l{1, 0};
  ::setsockopt(fd_, SOL_SOCKET, SO_LINGER, &l, sizeof l);
  const int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

Connection::~Connection() {
  if (fd_ >= 0) ::close(fd_);
}

std::string Connection::exchange(std::string_view out, std::size_t cap) {
  std::string in;
  std::size_t sent = 0;
  bool write_open = true;
  if (out.empty()) {
    ::shutdown(fd_, SHUT_WR);
    write_open = false;
  }
  char buf[16384];
  for (;;) {
    pollfd p{fd_, static_cast<short>(POLLIN | (write_open ? POLLOUT : 0)), 0};
    const int n = ::poll(&p, 1, -1);  // a server that never closes is libFuzzer's -timeout
    if (n < 0) {
      if (errno == EINTR) continue;
      finding("poll() failed", std::strerror(errno));
    }
    if (write_open && (p.revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t w = ::send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
      if (w > 0) sent += static_cast<std::size_t>(w);
      if (w < 0 && errno != EAGAIN && errno != EINTR) write_open = false;  // the server closed
      if (sent == out.size()) {
        ::shutdown(fd_, SHUT_WR);
        write_open = false;
      }
    }
    if (p.revents & (POLLIN | POLLERR | POLLHUP)) {
      const ssize_t r = ::recv(fd_, buf, sizeof buf, 0);
      if (r > 0) {
        in.append(buf, static_cast<std::size_t>(r));
        if (in.size() >= cap) return in;
      } else if (r == 0 || (errno != EAGAIN && errno != EINTR)) {
        return in;  // end of stream or reset: the server is done with us
      }
    }
  }
}

bool Connection::send_all(std::string_view data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t w = ::send(fd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (w > 0) {
      sent += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno == EAGAIN) {
      pollfd p{fd_, POLLOUT, 0};
      if (::poll(&p, 1, 3000) == 0) return false;
      continue;
    }
    return false;
  }
  return true;
}

long Connection::receive(std::string& buffer, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  int n;
  do n = ::poll(&p, 1, timeout_ms);
  while (n < 0 && errno == EINTR);
  if (n == 0) return -2;
  char buf[16384];
  ssize_t r;
  do r = ::recv(fd_, buf, sizeof buf, 0);
  while (r < 0 && errno == EINTR);
  if (r > 0) buffer.append(buf, static_cast<std::size_t>(r));
  return r < 0 ? (errno == EAGAIN ? -2 : -1) : static_cast<long>(r);
}

}  // namespace startle::fuzz
