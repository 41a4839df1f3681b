#include "server/http/host_allowlist.hpp"

#include <boost/asio/ip/address.hpp>

#include <algorithm>
#include <cctype>

namespace startle::server {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

bool is_ip_literal(const std::string& name) {
  boost::system::error_code ec;
  boost::asio::ip::make_address(name, ec);
  return !ec;
}

}  // namespace

HostAllowlist::HostAllowlist(const std::string& bind_address, const std::vector<std::string>& configured) {
  names_.push_back(lower(bind_address));
  for (const auto& c : configured) {
    if (c == "*") any_ = true;
    else names_.push_back(host_name(c).empty() ? lower(c) : host_name(c));
  }
}

std::string HostAllowlist::host_name(std::string_view h) {
  while (!h.empty() && (h.back() == ' ' || h.back() == '\t')) h.remove_suffix(1);
  while (!h.empty() && (h.front() == ' ' || h.front() == '\t')) h.remove_prefix(1);
  if (h.empty()) return {};
  std::string_view name;
  std::string_view port;  // what follows the name: empty or ":digits"
  if (h.front() == '[') {  // [v6]:port
    const auto close = h.find(']');
    if (close == std::string_view::npos) return {};
    name = h.substr(1, close - 1);
    port = h.substr(close + 1);
  } else {
    const auto colon = h.find(':');
    if (colon != std::string_view::npos && h.find(':', colon + 1) != std::string_view::npos) return {};
    name = h.substr(0, colon);
    if (colon != std::string_view::npos) port = h.substr(colon);
  }
  // RFC 9110 §7.2: Host is uri-host [":" port], port = *DIGIT. Anything else after the name
  // ("1@evil.example", "80 x") means a client or proxy that reads the header differently from us.
  if (!port.empty()) {
    if (port.front() != ':' || port.size() > 6) return {};
    for (const unsigned char c : port.substr(1))
      if (!std::isdigit(c)) return {};
  }
  if (!name.empty() && name.back() == '.') name.remove_suffix(1);  // "localhost." is localhost
  for (const unsigned char c : name)
    if (!(std::isalnum(c) || c == '-' || c == '.' || c == ':' || c == '_' || c == '%')) return {};
  return lower(name);
}

bool HostAllowlist::allows(std::string_view host_header) const {
  if (any_) return true;
  const std::string name = host_name(host_header);
  if (name.empty()) return false;
  if (name == "localhost" || is_ip_literal(name)) return true;
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

}  // namespace startle::server
