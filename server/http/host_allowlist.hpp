// Which Host headers the server answers (DNS-rebinding protection). A page on evil.example
// whose name is re-pointed at 127.0.0.1 reaches us with "Host: evil.example"; refusing names
// we do not know keeps such a page from reading the API or opening the WebSocket.
// Allowed: localhost, the bind address, any IP literal (a browser on an IP-literal origin is
// same-origin with us, so it cannot be a rebinding attack), and the configured names
// (`server.allowed_hosts`; "*" allows any host). Ports are ignored; names are case-insensitive.
#pragma once
#include <string>
#include <string_view>
#include <vector>

namespace startle::server {

class HostAllowlist {
 public:
  HostAllowlist() = default;  // allows localhost and IP literals only
  HostAllowlist(const std::string& bind_address, const std::vector<std::string>& configured);

  bool allows(std::string_view host_header) const;

  // "Example.org:8080" → "example.org", "[::1]:80" → "::1"; empty when malformed.
  static std::string host_name(std::string_view host_header);

 private:
  std::vector<std::string> names_;
  bool any_ = false;
};

}  // namespace startle::server
