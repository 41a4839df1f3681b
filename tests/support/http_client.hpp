// Small blocking HTTP and WebSocket clients (Boost.Beast) for tests and benches that talk to a
// real startle server over real sockets. Every operation has a timeout; nothing here is async
// from the caller's point of view.
#pragma once
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace startle::test {

namespace beast = boost::beast;
namespace asio = boost::asio;

struct HttpResult {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  nlohmann::json json() const { return nlohmann::json::parse(body); }
  bool is_json_error() const {
    auto j = nlohmann::json::parse(body, nullptr, false);
    return !j.is_discarded() && j.is_object() && j.contains("error") && j["error"].is_string() && j.contains("detail");
  }
  std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
};

// Runs the io_context until `done` or the timeout; on timeout closes `sock` and throws.
template <class Socket>
inline void run_until(asio::io_context& ioc, Socket& sock, const bool& done, std::chrono::milliseconds timeout,
                      const char* what) {
  ioc.restart();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done) {
    if (ioc.run_one_until(deadline) == 0 && !done) {
      beast::error_code ignored;
      sock.close(ignored);
      ioc.restart();
      ioc.run_for(std::chrono::milliseconds(200));  // let the cancelled handler run
      throw std::runtime_error(std::string("timeout: ") + what);
    }
  }
}

class HttpClient {
 public:
  HttpClient(std::string host, unsigned short port) : host_(std::move(host)), port_(port) {}

  HttpResult request(beast::http::verb method, const std::string& target, const std::string& body = "",
                     const std::string& content_type = "",
                     const std::map<std::string, std::string>& headers = {},
                     std::chrono::milliseconds timeout = std::chrono::seconds(30)) const {
    beast::http::request<beast::http::string_body> req{method, target, 11};
    req.set(beast::http::field::host, host_ + ":" + std::to_string(port_));
    for (const auto& [k, v] : headers) req.set(k, v);
    if (!content_type.empty()) req.set(beast::http::field::content_type, content_type);
    req.body() = body;
    if (!body.empty() || method == beast::http::verb::post || method == beast::http::verb::put) req.prepare_payload();
    std::string wire;
    {
      std::ostringstream os;
      os << req;
      wire = os.str();
    }
    return raw(wire, timeout, method == beast::http::verb::head);
  }

  HttpResult get(const std::string& target, const std::map<std::string, std::string>& headers = {}) const {
    return request(beast::http::verb::get, target, "", "", headers);
  }
  HttpResult post_json(const std::string& target, const nlohmann::json& body, const std::string& token = "") const {
    return request(beast::http::verb::post, target, body.dump(), "application/json", auth(token));
  }
  HttpResult put_json(const std::string& target, const nlohmann::json& body, const std::string& token = "") const {
    return request(beast::http::verb::put, target, body.dump(), "application/json", auth(token));
  }
  static std::map<std::string, std::string> auth(const std::string& token) {
    if (token.empty()) return {};
    return {{"Authorization", "Bearer " + token}};
  }

  // Sends raw bytes (possibly malformed HTTP) on a fresh connection and reads one response.
  HttpResult raw(const std::string& bytes, std::chrono::milliseconds timeout = std::chrono::seconds(30),
                 bool head = false) const {
    asio::io_context ioc;
    asio::ip::tcp::socket sock(ioc);
    sock.connect({asio::ip::make_address(host_), port_});
    bool done = false;
    beast::error_code ec;
    asio::async_write(sock, asio::buffer(bytes), [&](beast::error_code e, std::size_t) {
      ec = e;
      done = true;
    });
    run_until(ioc, sock, done, timeout, "HTTP write");
    // A server may answer (413, 431) and stop reading before the whole request was written:
    // read its response anyway.
    const beast::error_code write_ec = ec;
    beast::flat_buffer buffer;
    beast::http::response_parser<beast::http::string_body> parser;
    parser.body_limit(1ull << 30);
    parser.skip(head);
    done = false;
    beast::http::async_read(sock, buffer, parser, [&](beast::error_code e, std::size_t) {
      ec = e;
      done = true;
    });
    run_until(ioc, sock, done, timeout, "HTTP read");
    if (ec)
      throw std::runtime_error("HTTP read failed: " + ec.message() +
                               (write_ec ? " (after write error: " + write_ec.message() + ")" : std::string()));
    auto res = parser.release();
    HttpResult r;
    r.status = static_cast<int>(res.result_int());
    for (const auto& f : res) {
      std::string name(f.name_string());
      for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      r.headers[name] = std::string(f.value());
    }
    r.body = std::move(res.body());
    return r;
  }

 private:
  std::string host_;
  unsigned short port_;
};

// Builds a multipart/form-data body; returns {body, content type}.
struct MultipartBuilder {
  std::string boundary = "startle-test-boundary-7f3a";
  std::string body;
  MultipartBuilder& field(const std::string& name, const std::string& value) {
    body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"\r\n\r\n" + value + "\r\n";
    return *this;
  }
  MultipartBuilder& file(const std::string& name, const std::string& filename, const std::string& type,
                         const std::string& data) {
    body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"; filename=\"" + filename +
            "\"\r\nContent-Type: " + type + "\r\n\r\n" + data + "\r\n";
    return *this;
  }
  std::pair<std::string, std::string> finish() const {
    return {body + "--" + boundary + "--\r\n", "multipart/form-data; boundary=" + boundary};
  }
};

class WsClient {
 public:
  struct Message {
    bool binary = false;
    std::string data;
    nlohmann::json json() const { return nlohmann::json::parse(data); }
  };

  // Throws std::runtime_error on a failed handshake; handshake_status() tells the HTTP status.
  // receive_buffer_bytes > 0 shrinks the socket's kernel receive buffer (set before connecting,
  // so the TCP window stays small): a client that stops reading then blocks the server quickly.
  WsClient(const std::string& host, unsigned short port, const std::string& target = "/ws",
           const std::map<std::string, std::string>& headers = {},
           std::chrono::milliseconds timeout = std::chrono::seconds(30), int receive_buffer_bytes = 0)
      : ws_(ioc_) {
    auto& sock = beast::get_lowest_layer(ws_);
    const asio::ip::tcp::endpoint ep{asio::ip::make_address(host), port};
    sock.open(ep.protocol());
    if (receive_buffer_bytes > 0) sock.set_option(asio::socket_base::receive_buffer_size(receive_buffer_bytes));
    sock.connect(ep);
    ws_.set_option(beast::websocket::stream_base::decorator([headers](beast::websocket::request_type& req) {
      for (const auto& [k, v] : headers) req.set(k, v);
    }));
    ws_.read_message_max(64 << 20);
    bool done = false;
    beast::error_code ec;
    ws_.async_handshake(response_, host + ":" + std::to_string(port), target, [&](beast::error_code e) {
      ec = e;
      done = true;
    });
    run_until(ioc_, beast::get_lowest_layer(ws_), done, timeout, "WebSocket handshake");
    if (ec) throw std::runtime_error("WebSocket handshake failed: " + ec.message() + " (HTTP " +
                                     std::to_string(response_.result_int()) + ")");
  }

  int handshake_status() const { return static_cast<int>(response_.result_int()); }

  void send_json(const nlohmann::json& j, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const std::string text = j.dump();
    ws_.text(true);
    bool done = false;
    beast::error_code ec;
    ws_.async_write(asio::buffer(text), [&](beast::error_code e, std::size_t) {
      ec = e;
      done = true;
    });
    run_until(ioc_, beast::get_lowest_layer(ws_), done, timeout, "WebSocket write");
    if (ec) throw std::runtime_error("WebSocket write failed: " + ec.message());
  }

  // Next message, or nullopt on timeout (the connection stays usable) / close (closed() is true).
  std::optional<Message> read(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    if (closed_) return std::nullopt;
    if (!reading_) {
      reading_ = true;
      read_done_ = false;
      buffer_.consume(buffer_.size());
      ws_.async_read(buffer_, [this](beast::error_code e, std::size_t) {
        read_ec_ = e;
        read_done_ = true;
        reading_ = false;
      });
    }
    ioc_.restart();
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!read_done_)
      if (ioc_.run_one_until(deadline) == 0) break;
    if (!read_done_) return std::nullopt;
    if (read_ec_) {
      closed_ = true;
      close_reason_ = ws_.reason().reason.c_str();
      close_code_ = ws_.reason().code;
      return std::nullopt;
    }
    Message m;
    m.binary = ws_.got_binary();
    m.data = beast::buffers_to_string(buffer_.data());
    return m;
  }

  // Reads until a text message of `type` arrives (skipping others); nullopt on timeout/close.
  std::optional<nlohmann::json> read_type(const std::string& type, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      auto m = read(left);
      if (!m) return std::nullopt;
      if (m->binary) continue;
      auto j = m->json();
      if (j.value("type", "") == type) return j;
    }
    return std::nullopt;
  }

  bool closed() const { return closed_; }
  const std::string& close_reason() const { return close_reason_; }
  int close_code() const { return static_cast<int>(close_code_); }

  void close() {
    if (closed_) return;
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).close();
    closed_ = true;
  }

  // Stops reading from the socket entirely (a stalled client): nothing is read any more.
  asio::ip::tcp::socket& socket() { return beast::get_lowest_layer(ws_); }

 private:
  asio::io_context ioc_;
  beast::websocket::stream<asio::ip::tcp::socket> ws_;
  beast::websocket::response_type response_;
  beast::flat_buffer buffer_;
  bool reading_ = false, read_done_ = false, closed_ = false;
  beast::error_code read_ec_;
  std::string close_reason_;
  std::uint16_t close_code_ = 0;
};

// The HTTP status a rejected WebSocket upgrade gets (101 when it is accepted).
inline int ws_upgrade_status(const std::string& host, unsigned short port, const std::string& target,
                             const std::map<std::string, std::string>& headers) {
  HttpClient c(host, port);
  std::map<std::string, std::string> h = headers;
  h["Connection"] = "Upgrade";
  h["Upgrade"] = "websocket";
  h["Sec-WebSocket-Version"] = "13";
  h["Sec-WebSocket-Key"] = "dGhlIHNhbXBsZSBub25jZQ==";
  return c.request(beast::http::verb::get, target, "", "", h, std::chrono::seconds(10)).status;
}

}  // namespace startle::test
