// Small HTTP helpers shared by the routes and the WebSocket upgrade: query strings, percent
// decoding, and reading the operator token from a request.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/router.hpp"

namespace startle::server {

// Decodes %XX (and '+' as space when `plus_is_space`); nullopt on a malformed escape.
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space = false);

// "a=1&b=x%20y" → {a: 1, b: "x y"}; throws HttpError(400) on malformed escapes.
std::map<std::string, std::string> parse_query(std::string_view query);

// The token from "Authorization: Bearer <t>" (never from the URL); empty when none is given.
std::string request_token(const Request& req);

// The path of the request target, without the query.
std::string_view target_path(const Request& req);

}  // namespace startle::server
