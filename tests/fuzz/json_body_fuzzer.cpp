// json_body: the input is the body of a REST request sent as application/json (or, when its
// first line ends in CR LF within 200 bytes, that line is the Content-Type and the rest the
// body, so that the 415 answer, which quotes the header, is fuzzed too). It goes through
// json_body() (server/api/request_body.cpp: parse, must be an object) and the typed field
// accessors the routes use (required_string, optional_string/number/integer with ranges), and
// every outcome is turned into the response a route would send: the parsed object echoed by
// json_response(), or the HttpError as error_response(). Each response is serialised.
//
// Why: request bodies are the largest untrusted input of the REST API, and both the parser and
// the error path (which quotes what the client sent) must survive anything — invalid UTF-8,
// deep nesting, huge numbers. HttpError is the documented refusal; any other exception escaping
// (e.g. nlohmann's type_error.316 when dumping an echoed invalid string), a crash or a
// sanitizer report is a finding.
#include <boost/beast/http.hpp>

#include <cstdint>
#include <sstream>
#include <string>

#include "server/api/request_body.hpp"
#include "server/http/router.hpp"
#include "tests/fuzz/fuzz_util.hpp"

namespace http = boost::beast::http;
using startle::server::HttpError;
using startle::server::Request;
using startle::server::Response;

namespace {

void serialise(const Response& res) {
  std::ostringstream out;
  out << res;
  if (out.str().empty()) startle::fuzz::finding("an empty serialised response");
}

void answer_error(const Request& req, const HttpError& e) { serialise(startle::server::error_response(req, e.status, e.what(), e.detail)); }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::quiet_logs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view input(reinterpret_cast<const char*>(data), size);
  std::string_view content_type = "application/json; charset=utf-8";
  if (const auto eol = input.substr(0, 200).find("\r\n"); eol != std::string_view::npos) {
    content_type = input.substr(0, eol);
    input.remove_prefix(eol + 2);
  }
  Request req{http::verb::post, "/api/sessions", 11};
  req.set(http::field::host, "127.0.0.1");
  req.set(http::field::content_type, content_type);
  req.body().assign(input.data(), input.size());
  req.prepare_payload();
  nlohmann::json body;
  try {
    body = startle::server::json_body(req, /*allow_empty=*/size % 2 == 0);
  } catch (const HttpError& e) {
    answer_error(req, e);
    return 0;
  }
  // What the routes read from a body: the first keys, each with one accessor (which one
  // rotates with the key's position, so every accessor meets every kind of value).
  std::size_t n = 0;
  for (auto it = body.begin(); it != body.end() && n < 8; ++it, ++n) {
    const std::string& key = it.key();
    try {
      switch ((n + size) % 4) {
        case 0: startle::server::required_string(body, key); break;
        case 1: startle::server::optional_string(body, key); break;
        case 2: startle::server::optional_number(body, key, -180, 180); break;
        default: startle::server::optional_integer(body, key, 0, INT64_MAX); break;
      }
    } catch (const HttpError& e) {
      answer_error(req, e);
    }
  }
  try { startle::server::required_string(body, "missing-field"); } catch (const HttpError& e) { answer_error(req, e); }
  // Routes echo bodies back (a session's metadata, a saved config patch).
  serialise(startle::server::json_response(req, http::status::ok, {{"saved", body}}));
  return 0;
}
