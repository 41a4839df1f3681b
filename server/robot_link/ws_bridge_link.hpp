// The NAOqi bridge's transport on the server's WebSocket code: the bridge port is an HttpServer
// (server/http: the same listener, request limits, Host allowlist and RFC 6455 handshake checks as
// the dashboard's port) whose upgrade on "/" becomes the bridge's session — one write in flight,
// messages up to 16 MB (camera images), text and binary in.
#pragma once
#include <memory>
#include <string>

#include "core/robot/bridge_link.hpp"

namespace startle::server {

class WsBridgeLink : public robot::BridgeLink {
 public:
  WsBridgeLink(std::string bind, unsigned short port);  // port 0: any free port
  ~WsBridgeLink() override;

  void start(Handlers handlers) override;
  bool send_text(std::string text) override;
  unsigned short port() const override;
  void stop() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace startle::server
