// Raw TCP for robustness tests: send arbitrary bytes (malformed HTTP, hand-made WebSocket
// frames), read everything the server sends with a deadline, and parse what came back as HTTP
// responses or server WebSocket frames. Nothing here trusts the server to be well-behaved: a
// server that neither answers nor closes before the deadline is reported as a hang.
#pragma once
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tests/support/http_client.hpp"

namespace startle::test {

using Clock = std::chrono::steady_clock;

// One TCP connection driven by poll(): writes never block past the deadline, and whatever the
// server sends while we are still writing is kept.
class RawSocket {
 public:
  RawSocket(const std::string& host, unsigned short port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) throw std::runtime_error("bad address " + host);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
      throw std::runtime_error(std::string("connect failed: ") + std::strerror(errno));
    const int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~RawSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;

  // Writes all of `bytes` (reading meanwhile). False when the peer stopped accepting them
  // (reset, or the deadline passed with bytes still unsent).
  bool send(std::string_view bytes, Clock::time_point deadline) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      pollfd p{fd_, POLLOUT | POLLIN, 0};
      const int ms = remaining_ms(deadline);
      if (ms <= 0) return false;
      if (::poll(&p, 1, ms) <= 0) return false;
      if (p.revents & POLLIN) {
        if (!read_some()) {
          if (reset_) return false;
        }
      }
      if (p.revents & (POLLERR | POLLHUP)) {
        reset_ = reset_ || (p.revents & POLLERR);
        return false;
      }
      if (p.revents & POLLOUT) {
        const auto n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
        if (n < 0) {
          if (errno == EAGAIN || errno == EINTR) continue;
          reset_ = true;
          return false;
        }
        sent += static_cast<std::size_t>(n);
      }
    }
    return true;
  }

  void shutdown_write() { ::shutdown(fd_, SHUT_WR); }

  // Reads until the server closes or the deadline passes; true when it closed.
  bool read_until_close(Clock::time_point deadline) {
    while (!eof_) {
      if (!wait_readable(deadline)) return false;
      read_some();
    }
    return true;
  }

  // Reads until `done(received())` holds, the server closes or the deadline passes.
  template <class Pred>
  bool read_until(Clock::time_point deadline, Pred done) {
    while (!done(received_)) {
      if (eof_) return false;
      if (!wait_readable(deadline)) return false;
      read_some();
    }
    return true;
  }

  const std::string& received() const { return received_; }
  std::string take_received() { return std::exchange(received_, std::string()); }
  bool eof() const { return eof_; }
  bool reset() const { return reset_; }

 private:
  static int remaining_ms(Clock::time_point deadline) {
    return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
  }
  bool wait_readable(Clock::time_point deadline) {
    const int ms = remaining_ms(deadline);
    if (ms <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, ms) > 0;
  }
  // False at EOF or on an error (then reset_ is set).
  bool read_some() {
    char buf[65536];
    const auto n = ::recv(fd_, buf, sizeof buf, 0);
    if (n > 0) {
      received_.append(buf, static_cast<std::size_t>(n));
      return true;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return true;
    if (n < 0) reset_ = true;
    eof_ = true;
    return false;
  }

  int fd_ = -1;
  std::string received_;
  bool eof_ = false, reset_ = false;
};

// What one raw exchange produced.
struct RawReply {
  std::string bytes;         // everything received
  bool closed = false;       // the server closed the connection (FIN or reset) before the deadline
  bool reset = false;        // ... with a reset
  bool send_failed = false;  // the server stopped accepting the request bytes
  double elapsed_ms = 0;
};

// Connects, writes `request`, half-closes (so the server sees the end of the request stream,
// as a client that has nothing more to say) and reads until the server closes.
inline RawReply raw_exchange(const std::string& host, unsigned short port, std::string_view request,
                             std::chrono::milliseconds timeout = std::chrono::seconds(5), bool half_close = true) {
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  RawSocket s(host, port);
  RawReply r;
  r.send_failed = !s.send(request, deadline);
  if (half_close && !r.send_failed) s.shutdown_write();
  r.closed = s.read_until_close(deadline);
  r.reset = s.reset();
  r.bytes = s.received();
  r.elapsed_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return r;
}

// Parses back-to-back HTTP responses. `complete` is false when bytes remain that are not a
// whole response (garbage, or a response cut short).
struct ParsedResponses {
  std::vector<HttpResult> responses;
  bool complete = true;
  std::string error;
  std::size_t consumed = 0;  // bytes that belonged to responses (the rest may be WebSocket frames)
};

inline ParsedResponses parse_http_responses(std::string_view bytes, bool stop_after_101 = true) {
  namespace http = boost::beast::http;
  ParsedResponses out;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    http::response_parser<http::string_body> parser;
    parser.eager(true);
    parser.body_limit(1ull << 30);
    parser.header_limit(1u << 20);
    boost::beast::error_code ec;
    std::size_t used = 0;
    while (!parser.is_done() && pos + used < bytes.size()) {
      const auto n = parser.put(boost::asio::buffer(bytes.data() + pos + used, bytes.size() - pos - used), ec);
      if (ec == http::error::need_more) {
        ec = {};
        used += n;
        break;
      }
      if (ec) break;
      used += n;
      if (n == 0) break;
    }
    if (!ec && !parser.is_done() && parser.is_header_done()) {
      parser.put_eof(ec);  // a body delimited by the end of the connection
    }
    if (ec || !parser.is_done()) {
      out.complete = false;
      out.error = ec ? ec.message() : "incomplete response";
      return out;
    }
    pos += used;
    out.consumed = pos;
    auto res = parser.release();
    HttpResult r;
    r.status = static_cast<int>(res.result_int());
    for (const auto& f : res) {
      std::string name(f.name_string());
      for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      r.headers[name] = std::string(f.value());
    }
    r.body = std::move(res.body());
    out.responses.push_back(std::move(r));
    if (stop_after_101 && out.responses.back().status == 101) return out;
  }
  return out;
}

// ---- WebSocket frames (RFC 6455 §5.2), built by hand so they can be wrong on purpose ----

struct FrameSpec {
  FrameSpec(int op, std::string data, bool fin_bit = true, bool mask = true, int rsv_bits = 0,
            std::optional<std::uint64_t> declared = std::nullopt, int form = 0)
      : opcode(op), payload(std::move(data)), fin(fin_bit), masked(mask), rsv(rsv_bits), length(declared), length_form(form) {}
  int opcode = 1;
  std::string payload;
  bool fin = true;
  bool masked = true;
  int rsv = 0;                              // RSV1..3 bits as 0..7
  std::optional<std::uint64_t> length;      // the declared length (default: payload size)
  int length_form = 0;                      // 0: minimal, 16 or 64: force that encoding
  std::uint32_t mask_key = 0x37fa213d;
};

inline std::string ws_frame(const FrameSpec& f) {
  std::string out;
  out.push_back(static_cast<char>((f.fin ? 0x80 : 0) | ((f.rsv & 7) << 4) | (f.opcode & 0x0f)));
  const std::uint64_t len = f.length.value_or(f.payload.size());
  const char mask_bit = f.masked ? static_cast<char>(0x80) : 0;
  if ((len < 126 && f.length_form == 0)) {
    out.push_back(static_cast<char>(mask_bit | static_cast<char>(len)));
  } else if ((len <= 0xffff && f.length_form == 0) || f.length_form == 16) {
    out.push_back(static_cast<char>(mask_bit | 126));
    out.push_back(static_cast<char>((len >> 8) & 0xff));
    out.push_back(static_cast<char>(len & 0xff));
  } else {
    out.push_back(static_cast<char>(mask_bit | 127));
    for (int i = 7; i >= 0; --i) out.push_back(static_cast<char>((len >> (8 * i)) & 0xff));
  }
  if (f.masked) {
    const unsigned char key[4] = {static_cast<unsigned char>(f.mask_key >> 24), static_cast<unsigned char>(f.mask_key >> 16),
                                  static_cast<unsigned char>(f.mask_key >> 8), static_cast<unsigned char>(f.mask_key)};
    out.append(reinterpret_cast<const char*>(key), 4);
    for (std::size_t i = 0; i < f.payload.size(); ++i)
      out.push_back(static_cast<char>(static_cast<unsigned char>(f.payload[i]) ^ key[i % 4]));
  } else {
    out += f.payload;
  }
  return out;
}

inline std::string ws_text(std::string_view payload) { return ws_frame({1, std::string(payload)}); }

// A close frame's payload: the code (big-endian) and the reason.
inline std::string close_payload(std::uint16_t code, std::string_view reason = "") {
  std::string p;
  p.push_back(static_cast<char>(code >> 8));
  p.push_back(static_cast<char>(code & 0xff));
  p += reason;
  return p;
}

struct ServerFrame {
  bool fin = true;
  int opcode = 0;
  bool masked = false;
  std::string payload;
  int close_code() const {
    if (opcode != 8 || payload.size() < 2) return -1;
    return (static_cast<unsigned char>(payload[0]) << 8) | static_cast<unsigned char>(payload[1]);
  }
};

// Parses whole frames from the start of `bytes`; `consumed` tells how many bytes they used.
inline std::vector<ServerFrame> parse_ws_frames(std::string_view bytes, std::size_t* consumed = nullptr) {
  std::vector<ServerFrame> out;
  std::size_t pos = 0;
  for (;;) {
    if (bytes.size() - pos < 2) break;
    const auto b0 = static_cast<unsigned char>(bytes[pos]);
    const auto b1 = static_cast<unsigned char>(bytes[pos + 1]);
    std::size_t hdr = 2;
    std::uint64_t len = b1 & 0x7f;
    if (len == 126) {
      if (bytes.size() - pos < 4) break;
      len = (static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[pos + 2])) << 8) |
            static_cast<unsigned char>(bytes[pos + 3]);
      hdr = 4;
    } else if (len == 127) {
      if (bytes.size() - pos < 10) break;
      len = 0;
      for (int i = 0; i < 8; ++i) len = (len << 8) | static_cast<unsigned char>(bytes[pos + 2 + static_cast<std::size_t>(i)]);
      hdr = 10;
    }
    const bool masked = b1 & 0x80;
    if (masked) hdr += 4;
    if (bytes.size() - pos < hdr || bytes.size() - pos - hdr < len) break;
    ServerFrame f;
    f.fin = b0 & 0x80;
    f.opcode = b0 & 0x0f;
    f.masked = masked;
    f.payload = std::string(bytes.substr(pos + hdr, static_cast<std::size_t>(len)));
    out.push_back(std::move(f));
    pos += hdr + static_cast<std::size_t>(len);
  }
  if (consumed) *consumed = pos;
  return out;
}

}  // namespace startle::test
