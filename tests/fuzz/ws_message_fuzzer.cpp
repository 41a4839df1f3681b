// ws_message: client messages on the real /ws endpoint (ServerApp → HttpServer upgrade →
// StreamHub::check_upgrade/accept_upgrade → WsSession::on_read → StreamHub::handle_request,
// whose control messages reach perform_control and the FuzzController). Each line of the input
// is sent as one message on a WebSocket kept open across inputs (a fresh handshake per input
// would cost more than the message itself): as text when it is valid UTF-8, else as binary (a
// text message with invalid UTF-8 only reaches Beast's validator, which closes the connection).
// When the server closes (a protocol error, a message over server.ws.max_incoming_bytes) the
// next input reconnects.
//
// Why through a socket: handle_request is private and runs on a session's strand; the session
// is what parses the text, enforces the size limit and dumps the reply, and an exception there
// ends the I/O thread. Any crash, sanitizer report or uncaught exception is a finding, and so
// are an error the server logs (what its guards make of an escaped exception) and a reply that
// is not one JSON object with a string "type". The client is a minimal RFC 6455 client on a
// plain socket (masked frames out; pings answered; close ends the connection).
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "tests/fuzz/fuzz_server.hpp"

namespace {

constexpr std::size_t kMaxMessagesPerInput = 16;
constexpr int kReplyTimeoutMs = 3000;

struct Client {
  std::unique_ptr<startle::fuzz::Connection> conn;
  std::string buffer;  // bytes received and not yet parsed
  unsigned short port = 0;
  std::size_t connects = 0, closed_by_server = 0;  // closed: or no reply within the timeout

  void drop() {
    conn.reset();
    buffer.clear();
  }

  void connect() {
    conn = std::make_unique<startle::fuzz::Connection>(port);
    ++connects;
    buffer.clear();
    const bool sent = conn->send_all(
        "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
    std::size_t end;
    while (sent && (end = buffer.find("\r\n\r\n")) == std::string::npos)
      if (conn->receive(buffer, kReplyTimeoutMs) <= 0) break;
    if (!sent || buffer.rfind("HTTP/1.1 101", 0) != 0 || buffer.find("\r\n\r\n") == std::string::npos)
      startle::fuzz::finding("the WebSocket handshake with the fuzzed server failed", buffer);
    buffer.erase(0, buffer.find("\r\n\r\n") + 4);
  }

  void send_frame(unsigned opcode, std::string_view payload) {
    std::string f;
    f.push_back(static_cast<char>(0x80 | opcode));
    const std::size_t n = payload.size();
    if (n < 126) {
      f.push_back(static_cast<char>(0x80 | n));
    } else if (n < 65536) {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>(n >> 8));
      f.push_back(static_cast<char>(n & 0xff));
    } else {
      f.push_back(static_cast<char>(0x80 | 127));
      for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
    }
    const unsigned char mask[4] = {0x37, 0xfa, 0x21, 0x3d};
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    if (!conn->send_all(f)) throw std::runtime_error("send failed");
  }

  // The next data message; nullopt when the server closed the connection or sent nothing.
  std::optional<std::string> read_message() {
    std::string message;
    for (;;) {
      // A frame header: 2 bytes, then 2 or 8 bytes of length, then 4 of mask if masked.
      while (buffer.size() < 2)
        if (conn->receive(buffer, kReplyTimeoutMs) <= 0) return std::nullopt;
      const auto b0 = static_cast<unsigned char>(buffer[0]), b1 = static_cast<unsigned char>(buffer[1]);
      std::size_t header = 2, len = b1 & 0x7f;
      if (len == 126) header = 4;
      if (len == 127) header = 10;
      if (b1 & 0x80) header += 4;
      while (buffer.size() < header)
        if (conn->receive(buffer, kReplyTimeoutMs) <= 0) return std::nullopt;
      if (len >= 126) {
        len = 0;
        const std::size_t bytes = (b1 & 0x7f) == 126 ? 2 : 8;
        for (std::size_t i = 0; i < bytes; ++i) len = (len << 8) | static_cast<unsigned char>(buffer[2 + i]);
      }
      if (len > (64u << 20)) startle::fuzz::finding("the server sent a WebSocket frame over 64 MiB");
      while (buffer.size() < header + len)
        if (conn->receive(buffer, kReplyTimeoutMs) <= 0) return std::nullopt;
      std::string payload = buffer.substr(header, len);
      if (b1 & 0x80)
        for (std::size_t i = 0; i < len; ++i) payload[i] = static_cast<char>(payload[i] ^ buffer[header - 4 + i % 4]);
      buffer.erase(0, header + len);
      const unsigned opcode = b0 & 0x0f;
      if (opcode == 0x8) return std::nullopt;  // close
      if (opcode == 0x9) {                      // ping: answer as a client must
        send_frame(0xA, payload);
        continue;
      }
      if (opcode == 0xA) continue;  // pong
      message += payload;
      if (b0 & 0x80) return message;  // FIN
    }
  }

  // Sends one message and reads one reply; nullopt when the connection is gone.
  std::optional<std::string> round_trip(std::string_view text, bool binary) {
    if (!conn) connect();
    try {
      send_frame(binary ? 0x2 : 0x1, text);
    } catch (const std::runtime_error&) {
      ++closed_by_server;
      drop();
      return std::nullopt;
    }
    auto reply = read_message();
    if (!reply) {
      ++closed_by_server;
      drop();
    }
    return reply;
  }
};

// RFC 3629 UTF-8, as a WebSocket text message must be (no overlongs, surrogates or > U+10FFFF).
bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n;
    unsigned lo = 0x80, hi = 0xbf;
    if (c < 0x80) { ++i; continue; }
    if (c >= 0xc2 && c <= 0xdf) n = 1;
    else if (c >= 0xe0 && c <= 0xef) { n = 2; if (c == 0xe0) lo = 0xa0; if (c == 0xed) hi = 0x9f; }
    else if (c >= 0xf0 && c <= 0xf4) { n = 3; if (c == 0xf0) lo = 0x90; if (c == 0xf4) hi = 0x8f; }
    else return false;
    if (i + n >= s.size()) return false;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if (d < (k == 1 ? lo : 0x80) || d > (k == 1 ? hi : 0xbf)) return false;
    }
    i += n + 1;
  }
  return true;
}

Client* g_client = nullptr;
std::size_t g_inputs = 0;

void report() {
  if (!g_client) return;
  std::fprintf(stderr, "ws_message: %zu inputs, %zu connections, %zu closed by the server\n", g_inputs,
               g_client->connects, g_client->closed_by_server);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::FuzzServer::get();
  std::atexit(report);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto& server = startle::fuzz::FuzzServer::get();
  if (!g_client) g_client = new Client;
  if (g_client->port == 0) g_client->port = server.port();  // first input, or after a rebuild
  ++g_inputs;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  for (std::size_t n = 0; n < kMaxMessagesPerInput && start <= input.size(); ++n) {
    auto end = input.find('\n', start);
    if (end == std::string_view::npos) end = input.size();
    const auto message = input.substr(start, end - start);
    start = end + 1;
    if (message.empty()) continue;
    const auto reply = g_client->round_trip(message, !valid_utf8(message));
    if (!reply) break;
    const auto j = nlohmann::json::parse(*reply, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("type") || !j["type"].is_string())
      startle::fuzz::finding("a /ws reply is not a JSON object with a string 'type'", *reply);
  }
  server.quiesce();
  // Rebuild only between inputs, with our connection closed first.
  if (server.reset_due()) {
    g_client->drop();
    g_client->port = 0;
  }
  server.next_input();
  return 0;
}
