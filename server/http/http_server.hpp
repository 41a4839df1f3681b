// The asynchronous HTTP/1.1 server (Boost.Beast): accepts connections, reads one request at a
// time per connection with a body-size limit and a timeout, answers through the Router, keeps
// connections alive, and hands WebSocket upgrades to an UpgradeHandler. Runs on a caller-owned io_context driven by a small thread pool.
// Every request is screened on its header first (Host allowlist, Transfer-Encoding, limits on
// header, body and trailers) and every handler runs under one guard: whatever a client sends,
// it gets a JSON error and the server goes on.
#pragma once
#include <boost/asio.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "server/http/host_allowlist.hpp"
#include "server/http/router.hpp"

namespace startle::server {

// Takes over connections that ask for a WebSocket upgrade on its path.
class UpgradeHandler {
 public:
  virtual ~UpgradeHandler() = default;
  // A rejection (sent as plain HTTP), or nullopt to accept.
  virtual std::optional<Response> check_upgrade(const Request& req) const = 0;
  virtual void accept_upgrade(boost::asio::ip::tcp::socket socket, Request req) = 0;
};

struct HttpServerOptions {
  std::string bind = "127.0.0.1";
  unsigned short port = 8080;
  std::size_t max_body_bytes = 64 * 1024 * 1024;
  std::size_t max_header_bytes = 64 * 1024;
  std::chrono::seconds request_timeout{60};
  std::string upgrade_path = "/ws";
  UpgradeHandler* upgrade = nullptr;  // not owned; must outlive the server
  HostAllowlist allowed_hosts;        // requests for other Host names get 403
  int worker_threads = 2;             // for routes that RunOn::worker
};

class HttpServer {
 public:
  HttpServer(boost::asio::io_context& ioc, const HttpServerOptions& options, const Router& router);
  ~HttpServer();
  void start();  // throws if the address cannot be bound
  void stop();   // stops accepting; open sessions finish their current exchange
  unsigned short port() const;  // the bound port (useful with port 0 in tests)

 private:
  class Listener;
  std::shared_ptr<Listener> listener_;
  std::shared_ptr<boost::asio::thread_pool> workers_;
};

}  // namespace startle::server
