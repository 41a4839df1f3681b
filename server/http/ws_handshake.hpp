// Checks a WebSocket upgrade request (RFC 6455 §4.2.1) before Beast's accept sees it, so that a
// bad handshake gets the same JSON {error, detail} body as every other refusal instead of
// Beast's plain-text one, and a key that is not 16 bytes is refused instead of accepted.
#pragma once
#include "server/http/router.hpp"

#include <optional>
#include <string_view>

namespace startle::server {

// Whether `key` is the base64 encoding of exactly 16 bytes (24 characters ending in "==").
bool is_valid_websocket_key(std::string_view key);

// The refusal for a malformed upgrade request: 400 (HTTP/1.0, no or bad Sec-WebSocket-Key,
// repeated key), 426 with `Sec-WebSocket-Version: 13` (missing or other version); nullopt when
// the handshake is well formed.
std::optional<Response> check_websocket_handshake(const Request& req);

}  // namespace startle::server
