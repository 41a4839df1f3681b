// The transport under NaoqiRobot: the connection from the NAOqi bridge (bridge/PROTOCOL.md),
// carrying JSON text both ways and binary audio/image frames from the bridge. NaoqiRobot speaks
// the protocol; the transport is the server's WebSocket code (server/robot_link/ws_bridge_link.hpp),
// so core carries no network stack of its own.
#pragma once
#include <cstdint>
#include <functional>
#include <string>

namespace startle::robot {

class BridgeLink {
 public:
  struct Handlers {
    std::function<void(const std::string& text)> on_text;
    std::function<void(const std::uint8_t* data, std::size_t size)> on_binary;
    // The current connection ended (closed, lost, or replaced by a newer one).
    std::function<void(const std::string& reason)> on_disconnect;
  };
  virtual ~BridgeLink() = default;

  // Starts accepting. One bridge at a time: a new connection replaces the current one (a
  // restarted bridge). Handlers run on the link's thread; one that throws costs only its message.
  // Throws RobotError when it cannot listen.
  virtual void start(Handlers handlers) = 0;
  // Queues a text message for the current connection; false when there is none.
  virtual bool send_text(std::string text) = 0;
  virtual unsigned short port() const = 0;  // the bound port
  // Closes the connection and stops accepting; no handler runs once it has returned.
  virtual void stop() = 0;
};

}  // namespace startle::robot
