// http_request: the input is the raw byte stream of one client connection to the real server
// (ServerApp: HttpServer's parser with the configured header/body/trailer limits, Host check,
// WebSocket upgrade check, Router, every REST and study route, static files), written to a
// loopback socket. It may hold several pipelined requests, chunked bodies with trailers,
// multipart uploads, query strings and percent-escaped path captures.
//
// Why over a socket and not by calling the Router: the server's own read/reject/write loop
// (http_server.cpp) is where a request that cannot be parsed, is too large or names an unknown
// WebSocket path is answered, and an exception there kills an I/O thread. Any such crash,
// sanitizer report, leak or uncaught exception aborts this process and is a finding; so is an
// error the server logs (its guards log an exception that escaped a handler instead of dying,
// see server_errors_are_findings) and a response that carries the contents of a file outside
// the web root (kSecret). A 500 answer is counted and reported at exit; with
// STARTLE_FUZZ_500_IS_FINDING=1 it aborts too.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tests/fuzz/fuzz_server.hpp"

namespace {

constexpr std::size_t kMaxResponseBytes = 8u << 20;  // stop reading (and reset) beyond this

std::size_t g_inputs = 0, g_500 = 0;
bool g_500_is_finding = false;

void report() {
  std::fprintf(stderr, "http_request: %zu inputs, %zu with a 500 response\n", g_inputs, g_500);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::FuzzServer::get();
  const char* v = std::getenv("STARTLE_FUZZ_500_IS_FINDING");
  g_500_is_finding = v && *v && std::strcmp(v, "0") != 0;
  std::atexit(report);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto& server = startle::fuzz::FuzzServer::get();
  server.next_input();
  ++g_inputs;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::string out;
  {
    startle::fuzz::Connection c(server.port());
    out = c.exchange(input, kMaxResponseBytes);
  }
  server.quiesce();
  // (An input that carries the marker itself may see it echoed; libFuzzer learns the string
  // from the comparison below.)
  if (out.find(startle::fuzz::kSecret) != std::string::npos && input.find(startle::fuzz::kSecret) == std::string::npos)
    startle::fuzz::finding("a response contains a file from outside the web root", out);
  for (std::size_t p = out.find("HTTP/1."); p != std::string::npos; p = out.find("HTTP/1.", p + 1)) {
    if (out.compare(p + 8, 5, " 500 ") == 0) {
      ++g_500;
      if (g_500_is_finding) startle::fuzz::finding("the server answered 500 (internal error)", out.substr(p, 2000));
      break;
    }
  }
  return 0;
}
