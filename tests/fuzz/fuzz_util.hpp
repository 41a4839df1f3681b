// Small helpers every fuzz target uses: a scratch directory, reporting an invariant violation
// as a finding, quiet logs, and a plain POSIX loopback client (the client side of the server
// targets: blocking-free, no asio, so that it costs nothing to build and cannot share state
// with the server under test).
#pragma once
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace startle::fuzz {

// A scratch directory for this process, removed at exit.
const std::filesystem::path& scratch_dir();

// Aborts (a finding) with a message on stderr: for invariant violations a sanitizer cannot see.
[[noreturn]] void finding(std::string_view what, std::string_view detail = {});

// Quiets spdlog unless STARTLE_FUZZ_LOG is set (the product logs every refused request).
void quiet_logs();

// For the server targets: an error the server logs is a finding. The server's guards turn an
// exception that escaped a handler, an upgrade, a WebSocket message or an I/O thread into a log
// line and a 500 instead of a dead thread; to a fuzzer that line is the crash it would have
// been. STARTLE_FUZZ_LOG=1 also prints the server's log; STARTLE_FUZZ_ERRORS_ARE_FINDINGS=0
// only prints errors.
void server_errors_are_findings();


// One TCP connection to 127.0.0.1:port. System calls interrupted by libFuzzer's timers are
// retried. Closing sends a reset (SO_LINGER 0) so that a million connections leave no TIME_WAIT.
class Connection {
 public:
  explicit Connection(unsigned short port);  // a finding if the server does not accept
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Writes `out` and half-closes while reading everything the server sends until it closes
  // (at most `cap` bytes are kept; reading stops there). Writing and reading at once: a server
  // that answers pipelined requests while the client still writes must not deadlock us.
  std::string exchange(std::string_view out, std::size_t cap);

  bool send_all(std::string_view data);  // false when the server has gone
  // Appends what arrives within `timeout_ms` to `buffer`: >0 bytes read, 0 end of stream,
  // -1 error, -2 timeout.
  long receive(std::string& buffer, int timeout_ms);

 private:
  int fd_ = -1;
};
}  // namespace startle::fuzz
