#include "server/http/http_server.hpp"

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include "server/http/http_util.hpp"

namespace startle::server {
namespace beast = boost::beast;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

void fail(beast::error_code ec, const char* what) {
  // Clients that go away are normal; anything else is worth a line in the log.
  if (ec == beast::http::error::end_of_stream || ec == asio::error::operation_aborted ||
      ec == beast::error::timeout || ec == asio::error::connection_reset || ec == asio::error::eof)
    return;
  spdlog::debug("http {}: {}", what, ec.message());
}

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, const Router& router, const HttpServerOptions& options)
      : stream_(std::move(socket)), router_(router), options_(options) {}

  void run() {
    asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&Session::do_read, shared_from_this()));
  }

 private:
  void do_read() {
    parser_.emplace();
    parser_->body_limit(options_.max_body_bytes);
    parser_->header_limit(static_cast<std::uint32_t>(options_.max_header_bytes));
    stream_.expires_after(options_.request_timeout);
    beast::http::async_read(stream_, buffer_, *parser_,
                            beast::bind_front_handler(&Session::on_read, shared_from_this()));
  }

  // A request we cannot even parse still gets a JSON error; then the connection closes because
  // the rest of the stream cannot be trusted.
  void reject(beast::http::status status, const std::string& message, nlohmann::json detail = nullptr) {
    Request req;
    req.version(11);
    req.keep_alive(false);
    Response res = error_response(req, status, message, detail);
    res.keep_alive(false);
    send(std::move(res));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == beast::http::error::body_limit)
      return reject(beast::http::status::payload_too_large, "request body too large",
                    {{"limit_bytes", options_.max_body_bytes}});
    if (ec == beast::http::error::header_limit)
      return reject(beast::http::status::request_header_fields_too_large, "request header too large",
                    {{"limit_bytes", options_.max_header_bytes}});
    if (ec == beast::http::error::end_of_stream || ec == asio::error::eof || ec == beast::error::timeout ||
        ec == asio::error::operation_aborted || ec == asio::error::connection_reset)
      return fail(ec, "read");
    if (ec && ec.category() == beast::http::make_error_code(beast::http::error::bad_target).category())
      return reject(beast::http::status::bad_request, "malformed HTTP request", ec.message());
    if (ec) return fail(ec, "read");
    Request req = parser_->release();
    if (beast::websocket::is_upgrade(req)) {
      if (!options_.upgrade || target_path(req) != options_.upgrade_path) {
        send(error_response(req, beast::http::status::not_found, "no WebSocket endpoint here",
                            {{"path", std::string(target_path(req))}}));
        return;
      }
      if (auto rejection = options_.upgrade->check_upgrade(req)) {
        rejection->keep_alive(false);
        send(std::move(*rejection));
        return;
      }
      stream_.expires_never();
      options_.upgrade->accept_upgrade(stream_.release_socket(), std::move(req));
      return;
    }
    send(router_.dispatch(req));
  }

  void send(Response res) {
    // One write in flight per session: we only read the next request after this one is written.
    auto shared = std::make_shared<Response>(std::move(res));
    const bool close = shared->need_eof();
    beast::http::async_write(stream_, *shared,
                             [self = shared_from_this(), shared, close](beast::error_code ec, std::size_t) {
                               if (ec) return fail(ec, "write");
                               if (close) {
                                 beast::error_code ignored;
                                 self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                                 self->drain();
                                 return;
                               }
                               self->do_read();
                             });
  }

  // After refusing a request we half-close and discard what the client still sends (an
  // oversized body) for a short while: closing with unread data would reset the connection
  // and could destroy our error response before the client reads it.
  void drain() {
    if (drain_buffer_.empty()) {  // first call: one deadline for the whole drain
      stream_.expires_after(std::chrono::seconds(2));
      drain_buffer_.resize(16 * 1024);
    }
    stream_.async_read_some(asio::buffer(drain_buffer_), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      self->drained_ += n;
      if (!ec && self->drained_ < (64u << 20)) self->drain();
    });
  }

  beast::tcp_stream stream_;
  std::vector<char> drain_buffer_;
  std::size_t drained_ = 0;
  beast::flat_buffer buffer_;
  std::optional<beast::http::request_parser<beast::http::string_body>> parser_;
  const Router& router_;
  HttpServerOptions options_;  // a copy: a session may outlive the listener during shutdown
};

}  // namespace

class HttpServer::Listener : public std::enable_shared_from_this<HttpServer::Listener> {
 public:
  Listener(asio::io_context& ioc, const HttpServerOptions& o, const Router& router)
      : ioc_(ioc), acceptor_(asio::make_strand(ioc)), options_(o), router_(router) {}

  void open() {
    const tcp::endpoint endpoint{asio::ip::make_address(options_.bind), options_.port};
    acceptor_.open(endpoint.protocol());
    acceptor_.set_option(asio::socket_base::reuse_address(true));
    acceptor_.bind(endpoint);
    acceptor_.listen(asio::socket_base::max_listen_connections);
    do_accept();
  }

  void close() {
    asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
      beast::error_code ignored;
      self->acceptor_.close(ignored);
    });
  }

  unsigned short port() const { return acceptor_.local_endpoint().port(); }

 private:
  void do_accept() {
    acceptor_.async_accept(asio::make_strand(ioc_),
                           beast::bind_front_handler(&Listener::on_accept, shared_from_this()));
  }

  void on_accept(beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (ec) fail(ec, "accept");
    else std::make_shared<Session>(std::move(socket), router_, options_)->run();
    if (acceptor_.is_open()) do_accept();
  }

  asio::io_context& ioc_;
  tcp::acceptor acceptor_;
  HttpServerOptions options_;
  const Router& router_;
};

HttpServer::HttpServer(asio::io_context& ioc, const HttpServerOptions& options, const Router& router)
    : listener_(std::make_shared<Listener>(ioc, options, router)) {}

HttpServer::~HttpServer() = default;

void HttpServer::start() { listener_->open(); }
void HttpServer::stop() { listener_->close(); }
unsigned short HttpServer::port() const { return listener_->port(); }

}  // namespace startle::server
