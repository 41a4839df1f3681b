#include "server/http/router.hpp"

#include "server/http/http_util.hpp"
#include "core/util/json_limits.hpp"

#include <spdlog/spdlog.h>

namespace startle::server {
namespace {

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < path.size()) {
    while (i < path.size() && path[i] == '/') ++i;
    size_t j = path.find('/', i);
    if (j == std::string_view::npos) j = path.size();
    if (j > i) out.emplace_back(path.substr(i, j - i));
    i = j;
  }
  return out;
}

bool match(const std::vector<std::string>& pattern, const std::vector<std::string>& path,
           std::map<std::string, std::string>& params) {
  if (pattern.size() != path.size()) return false;
  for (size_t i = 0; i < pattern.size(); ++i) {
    const auto& p = pattern[i];
    if (p.size() > 2 && p.front() == '{' && p.back() == '}') {
      // Captures are percent-decoded; a malformed escape is kept verbatim for the handler to refuse.
      params[p.substr(1, p.size() - 2)] = percent_decode(path[i]).value_or(path[i]);
    }
    else if (p != path[i]) return false;
  }
  return true;
}

}  // namespace

Response json_response(const Request& req, http::status status, const nlohmann::json& body) {
  Response res{status, req.version()};
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = util::dump_safe(body);
  res.prepare_payload();
  return res;
}

Response error_response(const Request& req, http::status status, const std::string& message,
                        const nlohmann::json& detail) {
  // Messages and details often quote the request (an id, a path, a parser's complaint): they
  // are made printable here, once, instead of trusting every handler to do it.
  return json_response(req, status, {{"error", util::printable(message, 300)}, {"detail", util::printable_json(detail)}});
}

Response last_resort_response(unsigned version, http::status status) {
  // Built without nlohmann, so it cannot fail the way the response we wanted to send did.
  Response res{status, version};
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(false);
  res.body() = std::string(R"({"error":")") + std::string(http::obsolete_reason(status)) + R"(","detail":null})";
  res.prepare_payload();
  return res;
}

void Router::add(http::verb method, const std::string& pattern, Handler handler, RunOn run_on) {
  routes_.push_back(Route{method, pattern, split_path(pattern), std::move(handler), run_on});
}

bool Router::runs_on_worker(const Request& req) const {
  const auto segments = split_path(target_path(req));
  std::map<std::string, std::string> params;
  for (const auto& r : routes_) {
    if (r.method != req.method() || !match(r.segments, segments, params)) continue;
    return r.run_on == RunOn::worker;
  }
  return false;
}

std::vector<Router::RouteInfo> Router::routes() const {
  std::vector<RouteInfo> out;
  for (const auto& r : routes_) out.push_back({r.method, r.pattern});
  return out;
}

Response Router::dispatch(const Request& req) const {
  const std::string_view target = req.target();
  const auto q = target.find('?');
  const std::string_view path = target.substr(0, q);
  RouteMatch m;
  if (q != std::string_view::npos) m.query = std::string(target.substr(q + 1));
  const auto segments = split_path(path);
  bool path_known = false;
  try {
    for (const auto& r : routes_) {
      m.params.clear();
      if (!match(r.segments, segments, m.params)) continue;
      path_known = true;
      const bool head_as_get = req.method() == http::verb::head && r.method == http::verb::get;
      if (r.method != req.method() && !head_as_get) continue;
      Response res = r.handler(req, m);
      if (req.method() == http::verb::head) res.body().clear();
      return res;
    }
    if (path_known) return error_response(req, http::status::method_not_allowed, "method not allowed",
                                          {{"method", std::string(req.method_string())}});
    const bool is_api = path.substr(0, 5) == "/api/" || path == "/api";
    if (!is_api && fallback_ && (req.method() == http::verb::get || req.method() == http::verb::head))
      return fallback_(req, m);
    return error_response(req, http::status::not_found, "no such route", {{"path", std::string(path)}});
  } catch (...) {
    return error_for_current_exception(req);
  }
}

Response error_for_current_exception(const Request& req) noexcept {
  const std::string path = util::printable(target_path(req));
  try {
    try {
      throw;
    } catch (const HttpError& e) {
      return error_response(req, e.status, e.what(), e.detail);
    } catch (const nlohmann::json::exception& e) {
      // A handler read a field with the wrong type, or parsed a body itself.
      return error_response(req, http::status::bad_request, "bad JSON", e.what());
    } catch (const std::exception& e) {
      spdlog::error("handler for {} {} failed: {}", std::string(req.method_string()), path, util::printable(e.what()));
      return error_response(req, http::status::internal_server_error, "internal error", e.what());
    } catch (...) {
      spdlog::error("handler for {} {} failed with a non-standard exception", std::string(req.method_string()), path);
      return error_response(req, http::status::internal_server_error, "internal error");
    }
  } catch (...) {
    // Building the JSON error failed too (e.g. out of memory): a fixed body still answers.
    return last_resort_response(req.version(), http::status::internal_server_error);
  }
}

}  // namespace startle::server
