#include "server/http/http_util.hpp"

#include <cctype>

namespace startle::server {

std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = hex(s[i + 1]), lo = hex(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out.push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    } else if (plus_is_space && s[i] == '+') {
      out.push_back(' ');
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

std::map<std::string, std::string> parse_query(std::string_view query) {
  std::map<std::string, std::string> out;
  std::size_t i = 0;
  while (i <= query.size() && !query.empty()) {
    std::size_t j = query.find('&', i);
    if (j == std::string_view::npos) j = query.size();
    const auto pair = query.substr(i, j - i);
    if (!pair.empty()) {
      const auto eq = pair.find('=');
      auto key = percent_decode(pair.substr(0, eq), true);
      auto value = percent_decode(eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1), true);
      if (!key || !value)
        throw HttpError(http::status::bad_request, "malformed query string", {{"part", std::string(pair)}});
      out[*key] = *value;
    }
    if (j == query.size()) break;
    i = j + 1;
  }
  return out;
}

std::string request_token(const Request& req) {
  // Only the Authorization header: a token in a URL ends up in logs, browser history and Referer
  // headers. Browsers authorise their WebSocket with a first {"type": "auth"} message instead.
  const auto auth = req[http::field::authorization];
  constexpr std::string_view bearer = "Bearer ";
  if (auth.size() > bearer.size() && auth.substr(0, bearer.size()) == bearer) return std::string(auth.substr(bearer.size()));
  return {};
}

std::string_view target_path(const Request& req) {
  const std::string_view target = req.target();
  return target.substr(0, target.find('?'));
}

}  // namespace startle::server
