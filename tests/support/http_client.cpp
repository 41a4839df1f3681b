// The Beast/Asio side of tests/support/http_client.hpp, compiled once for every test file.
#include "tests/support/http_client.hpp"

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <cctype>
#include <sstream>
#include <stdexcept>

namespace startle::test {

namespace asio = boost::asio;

namespace {

// Runs the io_context until `done` or the timeout; on timeout closes `sock` and throws.
template <class Socket>
void run_until(asio::io_context& ioc, Socket& sock, const bool& done, std::chrono::milliseconds timeout,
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

}  // namespace

HttpResult HttpClient::request(beast::http::verb method, const std::string& target, const std::string& body,
                               const std::string& content_type, const std::map<std::string, std::string>& headers,
                               std::chrono::milliseconds timeout) const {
  beast::http::request<beast::http::string_body> req{method, target, 11};
  req.set(beast::http::field::host, host_ + ":" + std::to_string(port_));
  for (const auto& [k, v] : headers) req.set(k, v);
  if (!content_type.empty()) req.set(beast::http::field::content_type, content_type);
  req.body() = body;
  if (!body.empty() || method == beast::http::verb::post || method == beast::http::verb::put) req.prepare_payload();
  std::ostringstream wire;
  wire << req;
  return raw(wire.str(), timeout, method == beast::http::verb::head);
}

HttpResult HttpClient::raw(const std::string& bytes, std::chrono::milliseconds timeout, bool head) const {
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

struct WsClient::Connection {
  asio::io_context ioc;
  beast::websocket::stream<asio::ip::tcp::socket> ws{ioc};
  beast::websocket::response_type response;
  beast::flat_buffer buffer;
  bool reading = false, read_done = false;
  beast::error_code read_ec;
};

WsClient::WsClient(const std::string& host, unsigned short port, const std::string& target,
                   const std::map<std::string, std::string>& headers, std::chrono::milliseconds timeout,
                   int receive_buffer_bytes)
    : conn_(std::make_unique<Connection>()) {
  auto& ws = conn_->ws;
  auto& sock = beast::get_lowest_layer(ws);
  const asio::ip::tcp::endpoint ep{asio::ip::make_address(host), port};
  sock.open(ep.protocol());
  if (receive_buffer_bytes > 0) sock.set_option(asio::socket_base::receive_buffer_size(receive_buffer_bytes));
  sock.connect(ep);
  ws.set_option(beast::websocket::stream_base::decorator([headers](beast::websocket::request_type& req) {
    for (const auto& [k, v] : headers) req.set(k, v);
  }));
  ws.read_message_max(64 << 20);
  bool done = false;
  beast::error_code ec;
  ws.async_handshake(conn_->response, host + ":" + std::to_string(port), target, [&](beast::error_code e) {
    ec = e;
    done = true;
  });
  run_until(conn_->ioc, sock, done, timeout, "WebSocket handshake");
  if (ec) throw std::runtime_error("WebSocket handshake failed: " + ec.message() + " (HTTP " +
                                   std::to_string(conn_->response.result_int()) + ")");
}

WsClient::~WsClient() = default;

int WsClient::handshake_status() const { return static_cast<int>(conn_->response.result_int()); }

void WsClient::send_json(const nlohmann::json& j, std::chrono::milliseconds timeout) {
  const std::string text = j.dump();
  auto& ws = conn_->ws;
  ws.text(true);
  bool done = false;
  beast::error_code ec;
  ws.async_write(asio::buffer(text), [&](beast::error_code e, std::size_t) {
    ec = e;
    done = true;
  });
  run_until(conn_->ioc, beast::get_lowest_layer(ws), done, timeout, "WebSocket write");
  if (ec) throw std::runtime_error("WebSocket write failed: " + ec.message());
}

std::optional<WsClient::Message> WsClient::read(std::chrono::milliseconds timeout) {
  if (closed_) return std::nullopt;
  Connection& c = *conn_;
  if (!c.reading) {
    c.reading = true;
    c.read_done = false;
    c.buffer.consume(c.buffer.size());
    c.ws.async_read(c.buffer, [&c](beast::error_code e, std::size_t) {
      c.read_ec = e;
      c.read_done = true;
      c.reading = false;
    });
  }
  c.ioc.restart();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!c.read_done)
    if (c.ioc.run_one_until(deadline) == 0) break;
  if (!c.read_done) return std::nullopt;
  if (c.read_ec) {
    closed_ = true;
    close_reason_ = c.ws.reason().reason.c_str();
    close_code_ = c.ws.reason().code;
    return std::nullopt;
  }
  Message m;
  m.binary = c.ws.got_binary();
  m.data = beast::buffers_to_string(c.buffer.data());
  return m;
}

std::optional<nlohmann::json> WsClient::read_type(const std::string& type, std::chrono::milliseconds timeout) {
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

void WsClient::close() {
  if (closed_) return;
  beast::error_code ignored;
  beast::get_lowest_layer(conn_->ws).close(ignored);
  closed_ = true;
}

int ws_upgrade_status(const std::string& host, unsigned short port, const std::string& target,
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
