#include "server/robot_link/ws_bridge_link.hpp"

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <future>
#include <mutex>
#include <spdlog/spdlog.h>
#include <thread>

#include "core/robot/robot.hpp"
#include "server/http/http_server.hpp"
#include "server/http/router.hpp"

namespace startle::server {
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

constexpr std::size_t kMaxBridgeMessage = 16 * 1024 * 1024;  // a camera image with headroom

// The bridge's WebSocket session. Its state lives on its executor: one write in flight, the
// rest queued. Each event names the connection, so a replaced one cannot speak for the new one.
class BridgeSession : public std::enable_shared_from_this<BridgeSession> {
 public:
  struct Events {
    std::function<void(std::uint64_t, const std::string&)> on_text;
    std::function<void(std::uint64_t, const std::uint8_t*, std::size_t)> on_binary;
    std::function<void(std::uint64_t, const std::string&)> on_closed;
  };
  BridgeSession(tcp::socket socket, std::uint64_t id, Events events) : ws_(std::move(socket)), id_(id), events_(std::move(events)) {}

  void start(Request upgrade) {
    auto req = std::make_shared<Request>(std::move(upgrade));
    asio::dispatch(ws_.get_executor(), [self = shared_from_this(), req] {
      beast::get_lowest_layer(self->ws_).expires_never();  // the websocket's own timeouts apply now
      self->ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
      self->ws_.read_message_max(kMaxBridgeMessage);
      self->ws_.async_accept(*req, [self, req](beast::error_code ec) {
        if (ec) return self->fail("handshake failed: " + ec.message());
        self->read();
      });
    });
  }
  void send(std::string text) {
    asio::post(ws_.get_executor(), [self = shared_from_this(), t = std::move(text)]() mutable {
      if (self->closed_) return;
      self->queue_.push_back(std::move(t));
      if (!self->writing_) self->write_next();
    });
  }
  void close() {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      beast::get_lowest_layer(self->ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
      beast::get_lowest_layer(self->ws_).socket().close(ec);
    });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->fail(ec == websocket::error::closed ? "bridge closed the connection" : "connection lost: " + ec.message());
      const auto data = self->buffer_.cdata();
      if (self->ws_.got_text()) self->events_.on_text(self->id_, beast::buffers_to_string(data));
      else self->events_.on_binary(self->id_, static_cast<const std::uint8_t*>(data.data()), data.size());
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }
  void write_next() {
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(queue_.front()), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->queue_.pop_front();
      if (ec) return self->fail("write failed: " + ec.message());
      if (self->queue_.empty()) self->writing_ = false;
      else self->write_next();
    });
  }
  void fail(const std::string& reason) {
    if (closed_) return;
    closed_ = true;
    events_.on_closed(id_, reason);
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::deque<std::string> queue_;
  bool writing_ = false, closed_ = false;
  std::uint64_t id_;
  Events events_;
};

}  // namespace

struct WsBridgeLink::Impl : UpgradeHandler {
  asio::io_context ioc;
  Router router;
  HttpServerOptions options;
  std::unique_ptr<HttpServer> http;
  std::thread thread;
  std::mutex m;
  Handlers handlers;
  std::shared_ptr<BridgeSession> session;  // the current connection
  std::uint64_t session_id = 0, next_id = 0;
  bool started = false;

  std::optional<Response> check_upgrade(const Request&) const override { return std::nullopt; }

  void accept_upgrade(tcp::socket socket, Request req) override {
    std::shared_ptr<BridgeSession> old;
    std::uint64_t id;
    {
      std::lock_guard lock(m);
      id = ++next_id;
      old = std::exchange(session, std::make_shared<BridgeSession>(std::move(socket), id, events()));
      session_id = id;
    }
    if (old) {
      old->close();  // a restarted bridge replaces a stale connection
      guarded("disconnect", [&] { handlers.on_disconnect("replaced by a new bridge connection"); });
    }
    std::shared_ptr<BridgeSession> current;
    {
      std::lock_guard lock(m);
      current = session;
    }
    current->start(std::move(req));
  }

  BridgeSession::Events events() {
    BridgeSession::Events e;
    e.on_text = [this](std::uint64_t id, const std::string& text) {
      if (is_current(id)) guarded("message", [&] { handlers.on_text(text); });
    };
    e.on_binary = [this](std::uint64_t id, const std::uint8_t* d, std::size_t n) {
      if (is_current(id)) guarded("binary message", [&] { handlers.on_binary(d, n); });
    };
    e.on_closed = [this](std::uint64_t id, const std::string& reason) {
      {
        std::lock_guard lock(m);
        if (id != session_id || !session) return;  // a replaced connection: already reported
        session.reset();
      }
      guarded("disconnect", [&] { handlers.on_disconnect(reason); });
    };
    return e;
  }
  bool is_current(std::uint64_t id) {
    std::lock_guard lock(m);
    return session && id == session_id;
  }
  // A handler that throws (a malformed message) costs that message only.
  template <typename F>
  static void guarded(const char* what, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      spdlog::warn("naoqi bridge: bad {}: {}", what, e.what());
    }
  }
};

WsBridgeLink::WsBridgeLink(std::string bind, unsigned short port) : impl_(std::make_unique<Impl>()) {
  impl_->options.bind = std::move(bind);
  impl_->options.port = port;
  impl_->options.upgrade_path = "/";
  impl_->options.upgrade = impl_.get();
  impl_->options.allowed_hosts = HostAllowlist(impl_->options.bind, {});
  impl_->options.worker_threads = 1;
  impl_->options.max_body_bytes = 64 * 1024;
  impl_->router.set_fallback([](const Request& req, const RouteMatch&) {
    return error_response(req, beast::http::status::not_found, "this is the NAOqi bridge endpoint: connect with a WebSocket on /");
  });
  impl_->http = std::make_unique<HttpServer>(impl_->ioc, impl_->options, impl_->router);
  try {
    impl_->http->start();
  } catch (const std::exception& e) {
    throw robot::RobotError("naoqi bridge: cannot listen on " + impl_->options.bind + ":" + std::to_string(port) + ": " + e.what());
  }
}

WsBridgeLink::~WsBridgeLink() { stop(); }

void WsBridgeLink::start(Handlers handlers) {
  std::lock_guard lock(impl_->m);
  if (impl_->started) return;
  impl_->handlers = std::move(handlers);
  impl_->started = true;
  impl_->thread = std::thread([this] { impl_->ioc.run(); });
}

bool WsBridgeLink::send_text(std::string text) {
  std::lock_guard lock(impl_->m);
  if (!impl_->session) return false;
  impl_->session->send(std::move(text));
  return true;
}

unsigned short WsBridgeLink::port() const { return impl_->http->port(); }

void WsBridgeLink::stop() {
  if (!impl_->http) return;
  if (impl_->thread.joinable()) {
    // The acceptor and the socket are closed on their own thread, then the loop ends.
    std::promise<void> closed;
    auto done = closed.get_future();
    asio::post(impl_->ioc, [this, &closed] {
      impl_->http->stop();
      std::lock_guard lock(impl_->m);
      if (impl_->session) impl_->session->close();
      closed.set_value();
    });
    done.wait_for(std::chrono::seconds(2));
  }
  {
    std::lock_guard lock(impl_->m);
    impl_->session.reset();
  }
  impl_->ioc.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->http.reset();
}

}  // namespace startle::server
