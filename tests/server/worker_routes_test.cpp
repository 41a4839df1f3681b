// Routes marked RunOn::worker run off the I/O threads: with ONE I/O thread, a worker handler
// that blocks until another client has been answered must not stop that answer. (If it ran on
// the I/O thread this would deadlock, and the test would fail on its timeout.)
#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "server/http/http_server.hpp"
#include "tests/support/http_client.hpp"

namespace startle::test {
namespace {
using namespace std::chrono_literals;
namespace http = server::http;

TEST(WorkerRoutes, ASlowUploadHandlerDoesNotHoldUpOtherClients) {
  std::promise<void> health_answered;
  auto released = health_answered.get_future().share();
  server::Router router;
  router.add(http::verb::post, "/api/slow", [released](const server::Request& req, const server::RouteMatch&) {
    const bool released_in_time = released.wait_for(20s) == std::future_status::ready;
    return server::json_response(req, http::status::ok, {{"released", released_in_time}});
  }, server::RunOn::worker);
  router.add(http::verb::get, "/api/health", [](const server::Request& req, const server::RouteMatch&) {
    return server::json_response(req, http::status::ok, {{"ok", true}});
  });
  boost::asio::io_context ioc;
  server::HttpServerOptions options;
  options.port = 0;
  server::HttpServer http(ioc, options, router);
  http.start();
  std::thread io([&] { ioc.run(); });  // the only I/O thread

  HttpClient slow_client("127.0.0.1", http.port()), fast_client("127.0.0.1", http.port());
  auto slow = std::async(std::launch::async, [&] { return slow_client.post_json("/api/slow", nlohmann::json::object()); });
  std::this_thread::sleep_for(100ms);  // let the slow request reach its handler first
  const auto health = fast_client.get("/api/health");
  EXPECT_EQ(health.status, 200);
  health_answered.set_value();
  const auto slow_result = slow.get();
  EXPECT_EQ(slow_result.status, 200);
  EXPECT_EQ(slow_result.json()["released"], true);
  EXPECT_TRUE(router.runs_on_worker([] {
    server::Request r{http::verb::post, "/api/slow?x=1", 11};
    return r;
  }()));
  EXPECT_FALSE(router.runs_on_worker(server::Request{http::verb::get, "/api/health", 11}));
  http.stop();
  ioc.stop();
  io.join();
}

}  // namespace
}  // namespace startle::test
