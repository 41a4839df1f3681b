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
// `{"error": message, "detail": detail}`; message and detail are made printable (valid UTF-8).
Response error_response(const Request& req, http::status status, const std::string& message,
                        const nlohmann::json& detail = nullptr);
// Called inside a catch block: the JSON error for the exception in flight (HttpError → its
// status, json exceptions → 400, anything else → 500 and a log line). Never throws.
Response error_for_current_exception(const Request& req) noexcept;
// A fixed JSON error built without nlohmann, for when even building an error failed.
Response last_resort_response(unsigned version, http::status status);

// Where a route's handler runs: on the I/O thread that read the request, or on the server's
// worker pool for handlers that can take long (decoding an upload), so that they never hold up
// other clients' reads and writes.
enum class RunOn { io_thread, worker };

class Router {
 public:
  void add(http::verb method, const std::string& pattern, Handler handler, RunOn run_on = RunOn::io_thread);
  // Whether the route that dispatch() would pick for this request runs on the worker pool.
  bool runs_on_worker(const Request& req) const;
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
    RunOn run_on = RunOn::io_thread;
  };
  std::vector<Route> routes_;
  Handler fallback_;
};

}  // namespace startle::server
