// Maps (method, path pattern) to handlers. Patterns are literal segments or `{name}` captures:
// "/api/trials/{id}". Unknown paths give 404, a known path with another method 405.
#pragma once
#include <boost/beast/http.hpp>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace startle::server {

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

struct RouteMatch {
  std::map<std::string, std::string> params;  // captured `{name}` segments
  std::string query;                          // raw query string, without '?'
};

using Handler = std::function<Response(const Request&, const RouteMatch&)>;

// An error a handler throws to answer with `{"error": message, "detail": detail}`.
struct HttpError : std::runtime_error {
  HttpError(http::status s, const std::string& message, nlohmann::json detail = nullptr)
      : std::runtime_error(message), status(s), detail(std::move(detail)) {}
  http::status status;
  nlohmann::json detail;
};

Response json_response(const Request& req, http::status status, const nlohmann::json& body);
Response error_response(const Request& req, http::status status, const std::string& message,
                        const nlohmann::json& detail = nullptr);

class Router {
 public:
  void add(http::verb method, const std::string& pattern, Handler handler);
  // A fallback for GET/HEAD paths no route matched (static files).
  void set_fallback(Handler handler) { fallback_ = std::move(handler); }
  // Never throws: handler exceptions become JSON errors.
  Response dispatch(const Request& req) const;

  struct RouteInfo { http::verb method; std::string pattern; };
  std::vector<RouteInfo> routes() const;

 private:
  struct Route {
    http::verb method;
    std::string pattern;
    std::vector<std::string> segments;
    Handler handler;
  };
  std::vector<Route> routes_;
  Handler fallback_;
};

}  // namespace startle::server
