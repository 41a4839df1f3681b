#include "server/http/http_server.hpp"
#include "server/http/ws_handshake.hpp"

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include <cctype>

#include "core/util/json_limits.hpp"
#include "server/http/http_util.hpp"

namespace startle::server {
namespace beast = boost::beast;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

bool is_disconnect(beast::error_code ec) {
  return ec == beast::http::error::end_of_stream || ec == asio::error::eof || ec == beast::error::timeout ||
         ec == asio::error::operation_aborted || ec == asio::error::connection_reset;
}

void fail(beast::error_code ec, const char* what) {
  // Clients that go away are normal; anything else is worth a line in the log.
  if (is_disconnect(ec)) return;
  spdlog::debug("http {}: {}", what, ec.message());
}

bool is_parse_error(beast::error_code ec) {
  return ec.category() == beast::http::make_error_code(beast::http::error::bad_target).category();
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, const Router& router, const HttpServerOptions& options,
          std::shared_ptr<asio::thread_pool> workers)
      : stream_(std::move(socket)),
        // The buffer holds at most a header's worth: Beast needs a whole header (or chunked
        // trailer) in it to parse, so this bounds trailers too, which Beast's header_limit does
        // not (a trailer field over 64 KiB would make it throw length_error).
        buffer_(options.max_header_bytes),
        router_(router),
        options_(options),
        workers_(std::move(workers)) {}

  void run() {
    asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&Session::do_read, shared_from_this()));
  }

 private:
  // Runs one step of the session; an exception becomes a 500 and a log line, never a dead
  // io_context thread.
  template <class F>
  void guarded(const char* what, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      spdlog::error("http {}: {}", what, util::printable(e.what()));
      reject(beast::http::status::internal_server_error, "internal error");
    } catch (...) {
      spdlog::error("http {}: non-standard exception", what);
      reject(beast::http::status::internal_server_error, "internal error");
    }
  }

  void do_read() {
    parser_.emplace();
    parser_->body_limit(options_.max_body_bytes);
    parser_->header_limit(static_cast<std::uint32_t>(options_.max_header_bytes));
    stream_.expires_after(options_.request_timeout);
    beast::http::async_read_header(stream_, buffer_, *parser_,
                                   beast::bind_front_handler(&Session::on_header, shared_from_this()));
  }

  // A request we cannot parse or will not take still gets a JSON error; then the connection
  // closes because the rest of the stream cannot be trusted.
  void reject(beast::http::status status, const std::string& message, nlohmann::json detail = nullptr) {
    if (responded_) return close_now();  // a response is already on its way: do not start a second write
    Request req;
    req.version(11);
    req.keep_alive(false);
    Response res;
    try {
      res = error_response(req, status, message, detail);
    } catch (...) {
      res = last_resort_response(11, status);
    }
    res.keep_alive(false);
    send(std::move(res));
  }

  // Errors from reading the header or the body.
  void on_read_error(beast::error_code ec) {
    using he = beast::http::error;
    if (ec == he::body_limit)
      return reject(beast::http::status::payload_too_large, "request body too large",
                    {{"limit_bytes", options_.max_body_bytes}});
    if (ec == he::header_limit || ec == he::buffer_overflow)
      return reject(beast::http::status::request_header_fields_too_large, "request header or trailer too large",
                    {{"limit_bytes", options_.max_header_bytes}});
    if (is_disconnect(ec)) return fail(ec, "read");
    if (ec == he::bad_transfer_encoding)
      return reject(beast::http::status::bad_request, "conflicting or repeated Transfer-Encoding / Content-Length");
    if (is_parse_error(ec)) return reject(beast::http::status::bad_request, "malformed HTTP request", ec.message());
    return fail(ec, "read");
  }

  // What we refuse from the header alone, before reading a body.
  std::optional<Response> screen(const Request& head) const {
    if (head.target().empty() || head.target().front() != '/')  // origin-form only: we are no proxy
      return error_response(head, beast::http::status::bad_request, "request target must be a path starting with '/'");
    if (head.count(beast::http::field::host) > 1)  // RFC 9112 §3.2: more than one Host is a 400
      return error_response(head, beast::http::status::bad_request, "more than one Host header");
    const auto host = head[beast::http::field::host];
    if (head.version() >= 11 && host.empty())
      return error_response(head, beast::http::status::bad_request, "missing Host header");
    if (!host.empty() && !options_.allowed_hosts.allows(host))
      return error_response(head, beast::http::status::forbidden, "host not allowed",
                            {{"host", std::string(host)}, {"hint", "add it to server.allowed_hosts"}});
    const auto te = head[beast::http::field::transfer_encoding];
    if (head.count(beast::http::field::transfer_encoding) > 0 && te.empty())
      return error_response(head, beast::http::status::bad_request, "empty Transfer-Encoding");
    if (!te.empty() && lower(te) != "chunked")
      return error_response(head, beast::http::status::not_implemented, "unsupported Transfer-Encoding",
                            {{"transfer_encoding", std::string(te)}, {"supported", "chunked"}});
    return std::nullopt;
  }

  void on_header(beast::error_code ec, std::size_t) {
    if (ec) return on_read_error(ec);
    guarded("header", [&] {
      if (auto refusal = screen(parser_->get())) {
        refusal->keep_alive(false);
        return send(std::move(*refusal));
      }
      if (parser_->is_done()) return on_read({}, 0);
      beast::http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&Session::on_read, shared_from_this()));
    });
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return on_read_error(ec);
    guarded("request", [&] { handle(parser_->release()); });
  }

  void handle(Request req) {
    if (beast::websocket::is_upgrade(req)) {
      if (!options_.upgrade || target_path(req) != options_.upgrade_path) {
        send(error_response(req, beast::http::status::not_found, "no WebSocket endpoint here",
                            {{"path", std::string(target_path(req))}}));
        return;
      }
      if (auto malformed = check_websocket_handshake(req)) {
        malformed->keep_alive(false);
        send(std::move(*malformed));
        return;
      }
      if (auto rejection = options_.upgrade->check_upgrade(req)) {
        rejection->keep_alive(false);
        send(std::move(*rejection));
        return;
      }
      stream_.expires_never();
      responded_ = true;  // the socket is the WebSocket session's now
      options_.upgrade->accept_upgrade(stream_.release_socket(), std::move(req));
      return;
    }
    if (workers_ && router_.runs_on_worker(req)) {
      // The handler may take long (decoding an upload): run it off the I/O threads and answer
      // on this session's strand when it is done. No read starts before that answer is sent.
      auto shared = std::make_shared<Request>(std::move(req));
      stream_.expires_never();
      asio::post(*workers_, [self = shared_from_this(), shared] {
        Response res = self->router_.dispatch(*shared);  // never throws
        asio::post(self->stream_.get_executor(), [self, res = std::move(res)]() mutable {
          self->guarded("response", [&] { self->send(std::move(res)); });
        });
      });
      return;
    }
    send(router_.dispatch(req));
  }

  void send(Response res) {
    // One write in flight per session: we only read the next request after this one is written.
    responded_ = true;
    auto shared = std::make_shared<Response>(std::move(res));
    const bool close = shared->need_eof();
    stream_.expires_after(options_.request_timeout);  // a client that never reads does not hold us
    beast::http::async_write(stream_, *shared,
                             [self = shared_from_this(), shared, close](beast::error_code ec, std::size_t) {
                               self->responded_ = false;
                               if (ec) return fail(ec, "write");
                               if (close) {
                                 beast::error_code ignored;
                                 self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                                 self->drain();
                                 return;
                               }
                               self->guarded("read", [&] { self->do_read(); });
                             });
  }

  void close_now() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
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
  std::shared_ptr<asio::thread_pool> workers_;
  bool responded_ = false;  // a write (or the WebSocket hand-over) is under way
};

}  // namespace

class HttpServer::Listener : public std::enable_shared_from_this<HttpServer::Listener> {
 public:
  Listener(asio::io_context& ioc, const HttpServerOptions& o, const Router& router,
           std::shared_ptr<asio::thread_pool> workers)
      : ioc_(ioc), acceptor_(asio::make_strand(ioc)), options_(o), router_(router), workers_(std::move(workers)) {}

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
    else {
      try {
        std::make_shared<Session>(std::move(socket), router_, options_, workers_)->run();
      } catch (const std::exception& e) {  // e.g. out of memory: drop this one, keep accepting
        spdlog::error("http accept: {}", e.what());
      }
    }
    if (acceptor_.is_open()) do_accept();
  }

  asio::io_context& ioc_;
  tcp::acceptor acceptor_;
  HttpServerOptions options_;
  const Router& router_;
  std::shared_ptr<asio::thread_pool> workers_;
};

HttpServer::HttpServer(asio::io_context& ioc, const HttpServerOptions& options, const Router& router)
    : workers_(std::make_shared<asio::thread_pool>(static_cast<std::size_t>(std::max(1, options.worker_threads)))) {
  listener_ = std::make_shared<Listener>(ioc, options, router, workers_);
}

HttpServer::~HttpServer() {
  workers_->stop();
  workers_->join();
}

void HttpServer::start() { listener_->open(); }
void HttpServer::stop() { listener_->close(); }
unsigned short HttpServer::port() const { return listener_->port(); }

}  // namespace startle::server
