// Small blocking HTTP and WebSocket clients (Boost.Beast) for tests and benches that talk to a
// real startle server over real sockets. Every operation has a timeout; nothing here is async
// from the caller's point of view.
//
// Only declarations live here: the Beast/Asio code is compiled once, in http_client.cpp (the
// startle_test_support library). Instantiating the WebSocket stream templates in every test
// file that includes this header used to be the largest part of the sanitizer build.
#pragma once
#include <boost/beast/http/verb.hpp>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

namespace startle::test {

namespace beast = boost::beast;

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

class HttpClient {
 public:
  HttpClient(std::string host, unsigned short port) : host_(std::move(host)), port_(port) {}

  HttpResult request(beast::http::verb method, const std::string& target, const std::string& body = "",
                     const std::string& content_type = "",
                     const std::map<std::string, std::string>& headers = {},
                     std::chrono::milliseconds timeout = std::chrono::seconds(30)) const;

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
                 bool head = false) const;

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
           std::chrono::milliseconds timeout = std::chrono::seconds(30), int receive_buffer_bytes = 0);
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  int handshake_status() const;

  void send_json(const nlohmann::json& j, std::chrono::milliseconds timeout = std::chrono::seconds(10));

  // Next message, or nullopt on timeout (the connection stays usable) / close (closed() is true).
  std::optional<Message> read(std::chrono::milliseconds timeout = std::chrono::seconds(10));

  // Reads until a text message of `type` arrives (skipping others); nullopt on timeout/close.
  std::optional<nlohmann::json> read_type(const std::string& type,
                                          std::chrono::milliseconds timeout = std::chrono::seconds(10));

  bool closed() const { return closed_; }
  const std::string& close_reason() const { return close_reason_; }
  int close_code() const { return static_cast<int>(close_code_); }

  // Closes the TCP connection without a WebSocket close handshake.
  void close();

 private:
  struct Connection;  // io_context + websocket stream + read buffer (http_client.cpp)
  std::unique_ptr<Connection> conn_;
  bool closed_ = false;
  std::string close_reason_;
  std::uint16_t close_code_ = 0;
};

// The HTTP status a rejected WebSocket upgrade gets (101 when it is accepted).
int ws_upgrade_status(const std::string& host, unsigned short port, const std::string& target,
                      const std::map<std::string, std::string>& headers);

}  // namespace startle::test
