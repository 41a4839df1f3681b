#include "server/http/ws_handshake.hpp"

#include <cstddef>
#include <string>

namespace startle::server {

namespace {

bool is_base64_char(unsigned char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '/';
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

bool is_valid_websocket_key(std::string_view key) {
  key = trimmed(key);
  // 16 bytes = 5 groups of 3 (20 characters) + 1 byte (2 characters + "==").
  if (key.size() != 24 || key.substr(22) != "==") return false;
  for (std::size_t i = 0; i < 22; ++i)
    if (!is_base64_char(static_cast<unsigned char>(key[i]))) return false;
  // The last data character carries 2 bits of the 16th byte; its low 4 bits must be zero.
  const char last = key[21];
  return last == 'A' || last == 'Q' || last == 'g' || last == 'w';
}

std::optional<Response> check_websocket_handshake(const Request& req) {
  if (req.version() < 11)
    return error_response(req, http::status::bad_request, "WebSocket upgrade needs HTTP/1.1");
  std::size_t keys = 0;
  for (auto it = req.find(http::field::sec_websocket_key); it != req.end() && it->name() == http::field::sec_websocket_key; ++it)
    ++keys;
  if (keys == 0)
    return error_response(req, http::status::bad_request, "WebSocket upgrade without Sec-WebSocket-Key");
  if (keys > 1)
    return error_response(req, http::status::bad_request, "WebSocket upgrade with more than one Sec-WebSocket-Key");
  if (!is_valid_websocket_key(req[http::field::sec_websocket_key]))
    return error_response(req, http::status::bad_request, "Sec-WebSocket-Key must be 16 bytes in base64",
                          {{"length", req[http::field::sec_websocket_key].size()}});
  if (trimmed(req[http::field::sec_websocket_version]) != "13") {
    Response res = error_response(req, http::status::upgrade_required, "unsupported WebSocket version",
                                  {{"version", std::string(req[http::field::sec_websocket_version])}, {"supported", "13"}});
    res.set(http::field::sec_websocket_version, "13");
    return res;
  }
  return std::nullopt;
}

}  // namespace startle::server
