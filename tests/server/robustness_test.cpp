// The real `startle serve` against malformed input over raw TCP (issue 20): request lines,
// headers, Content-Length / chunked / Transfer-Encoding framing, JSON bodies (malformed and
// deeply nested), invalid UTF-8 that an error body could echo, path traversal, Range, query
// strings, the Host allowlist and token-in-URL, WebSocket upgrades, WebSocket frames after a
// successful upgrade, and lying WAV uploads. Every request must get a 4xx with a JSON body (or,
// where noted, a specific non-4xx); never a 5xx (501/505 only where HTTP prescribes them), a
// hang (nothing and no close within 5 s) or a crash. The server is probed with /api/health after
// every request; a server that died is reported with its stderr and restarted, so one crash
// does not hide the next. After each batch the server must answer /api/health.
//
// When a connection may close without any response: only for requests that are incomplete when
// the client half-closes (a request line or header without its end, a body shorter than its
// Content-Length, a chunked body without its last chunk). RFC 9112 §9.6/§8: the server cannot
// answer a message it never received; a 400 is also fine. Every other request must be answered.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <iostream>
#include <set>
#include <thread>

#include "core/config/config_loader.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/raw_socket.hpp"
#include "tests/support/server_process.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr auto kHang = 5s;  // no answer and no close within this: a hang
const std::string kSecret = "TOP-SECRET-outside-the-web-root-3f9c";

// ---------------------------------------------------------------- the server under test

struct Site {
  fs::path dir, data, web;
};

Site make_site(const std::string& name) {
  Site s{scratch_dir(name), {}, {}};
  s.data = s.dir / "data";
  s.web = s.dir / "web";
  fs::create_directories(s.web / "assets");
  std::ofstream(s.web / "index.html") << "<!doctype html><title>startle</title>";
  std::ofstream(s.web / "assets" / "clip.bin", std::ios::binary) << std::string(1000, 'v');
  std::ofstream(s.web / "assets" / "empty.bin", std::ios::binary);
  std::ofstream(s.dir / "secret.txt") << kSecret;  // one level above the web root
  return s;
}

// The default body limit (64 MB) so that deep JSON reaches the parser instead of a 413.
std::vector<std::string> serve_args(const Site& s, bool fear) {
  std::vector<std::string> a = {"--set", "server.data_dir=" + s.data.string(), "--set", "server.web_root=" + s.web.string(),
                                "--set", "log.level=warn", "--set", "sim.speech_dir=" + (s.dir / "speech").string(),
                                "--set", "pipeline.clip_dir=" + (s.dir / "clips").string()};
  if (!fear) a.push_back("--no-fear");
  return a;
}

std::string printable(std::string_view s, std::size_t max = 300) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && out.size() < max; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == '\r') out += "\\r";
    else if (c == '\n') out += "\\n";
    else if (c < 0x20 || c >= 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  if (s.size() > max) out += "…(" + std::to_string(s.size()) + " bytes)";
  return out;
}

// One `startle serve`; restarted when a request killed it.
class Target {
 public:
  Target(const std::string& name, bool fear) : site_(make_site(name)), fear_(fear) { start(); }

  const std::string host() const { return proc_->host(); }
  unsigned short port() const { return proc_->port(); }
  std::string authority() const { return host() + ":" + std::to_string(port()); }
  const std::string& token() const { return token_; }
  const Site& site() const { return site_; }
  int crashes() const { return crashes_; }

  // GET /api/health answers 200 within the hang limit.
  bool healthy(std::string* why = nullptr) const {
    try {
      const auto r = raw_exchange(host(), port(),
                                  "GET /api/health HTTP/1.1\r\nHost: " + authority() + "\r\nConnection: close\r\n\r\n", kHang);
      const auto p = parse_http_responses(r.bytes);
      if (!p.responses.empty() && p.responses[0].status == 200) return true;
      if (why) *why = r.bytes.empty() ? (r.closed ? "closed without a response" : "no response") : printable(r.bytes);
    } catch (const std::exception& e) {
      if (why) *why = e.what();
    }
    return false;
  }

  // After a failed health probe: why (its stderr), then a fresh server on the same data.
  std::string restart() {
    ++crashes_;
    // Give a dying process (sanitizer report, terminate message) a moment to write its stderr.
    std::string err;
    for (int i = 0; i < 30; ++i) {
      err = proc_->stderr_text();
      if (err.find("SUMMARY") != std::string::npos || err.find("terminate") != std::string::npos) break;
      std::this_thread::sleep_for(100ms);
    }
    proc_.reset();  // SIGKILL if it is still there (hung), and reap it
    start();
    auto tail = err.size() > 2500 ? err.substr(0, 2500) : err;
    return tail;
  }

 private:
  void start() {
    proc_ = std::make_unique<ServerProcess>(site_.dir, serve_args(site_, fear_), std::chrono::seconds(120));
    std::ifstream in(site_.data / "operator_token");
    std::getline(in, token_);
  }

  Site site_;
  bool fear_;
  std::unique_ptr<ServerProcess> proc_;
  std::string token_;
  int crashes_ = 0;
};

// ---------------------------------------------------------------- requests and their judgement

using Statuses = std::set<int>;  // empty: any 4xx

struct Case {
  Case(std::string n, std::string b, Statuses s, bool silent = false, std::function<std::string(const HttpResult&)> f = {})
      : name(std::move(n)), bytes(std::move(b)), statuses(std::move(s)), silent_ok(silent), check(std::move(f)) {}
  std::string name;
  std::string bytes;
  Statuses statuses;
  bool silent_ok = false;  // an incomplete request: closing without a response is allowed
  // Extra check on the first response; returns a problem or "".
  std::function<std::string(const HttpResult&)> check;
};

// What a test needs to build requests before the server is known (for counting) or after.
struct Ctx {
  std::string authority = "127.0.0.1:1";
  std::string token = "token-placeholder-0000";
  std::string bearer() const { return "Authorization: Bearer " + token + "\r\n"; }
  std::string host_line() const { return "Host: " + authority + "\r\n"; }
};

// "METHOD target HTTP/1.1", Host, `headers` (each ending in \r\n), Content-Length when there is
// a body and `headers` sets no framing, the body.
std::string req(const Ctx& c, const std::string& method, const std::string& target, const std::string& headers = "",
                const std::string& body = "") {
  std::string h = headers;
  std::string lower_h = h;
  for (auto& ch : lower_h) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  const bool framed = lower_h.find("content-length:") != std::string::npos || lower_h.find("transfer-encoding:") != std::string::npos;
  if (!framed && (!body.empty() || method == "POST" || method == "PUT")) h += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  return method + " " + target + " HTTP/1.1\r\n" + c.host_line() + h + "\r\n" + body;
}

std::string json_ct() { return "Content-Type: application/json\r\n"; }

bool is_json_error(const HttpResult& r) { return r.is_json_error(); }

std::string describe(const HttpResult& r) {
  return std::to_string(r.status) + " " + printable(r.body, 240);
}

// "" when the reply is acceptable for the case, else what is wrong.
std::string judge(const Case& c, const RawReply& r) {
  const auto parsed = parse_http_responses(r.bytes);
  if (!r.closed) {
    if (parsed.responses.empty()) return "hang: no response and no close within 5 s";
    return "hang: answered " + describe(parsed.responses[0]) + " but did not close within 5 s of the client's end of stream";
  }
  if (parsed.responses.empty()) {
    if (r.bytes.empty()) return c.silent_ok ? "" : "closed the connection without any response";
    return "reply is not HTTP: " + printable(r.bytes);
  }
  const auto& first = parsed.responses[0];
  for (const auto& res : parsed.responses) {
    if (res.status >= 500 && !c.statuses.count(res.status)) return "server error " + describe(res);
    if (res.status >= 400) {
      if (!is_json_error(res)) return "error without a JSON {error, detail} body: " + describe(res);
      if (res.header("content-type").rfind("application/json", 0) != 0)
        return "error with Content-Type '" + res.header("content-type") + "': " + describe(res);
    }
  }
  const bool status_ok = c.statuses.empty() ? (first.status >= 400 && first.status < 500) : c.statuses.count(first.status) > 0;
  if (!status_ok) {
    std::string want;
    for (int s : c.statuses) want += (want.empty() ? "" : "/") + std::to_string(s);
    return "expected " + (want.empty() ? std::string("a 4xx") : want) + ", got " + describe(first);
  }
  if (!parsed.complete && parsed.responses.back().status != 101)
    return "bytes after the response(s) that are not HTTP: " + printable(r.bytes.substr(parsed.consumed));
  if (c.check) return c.check(first);
  return "";
}

struct BatchResult {
  int requests = 0, failures = 0, crashes = 0;
};

// Sends every case, judges it, probes health after it; restarts the server after a crash.
BatchResult run_batch(Target& t, const std::string& batch, const std::vector<Case>& cases) {
  BatchResult b;
  for (const auto& c : cases) {
    ++b.requests;
    RawReply r;
    std::string problem;
    try {
      r = raw_exchange(t.host(), t.port(), c.bytes, kHang);
      problem = judge(c, r);
    } catch (const std::exception& e) {
      problem = std::string("client error: ") + e.what();
    }
    std::string why;
    if (!t.healthy(&why)) {
      ++b.crashes;
      const std::string err = t.restart();
      problem += (problem.empty() ? "" : "; ") + std::string("the server stopped answering /api/health (") + why +
                 "); its stderr:\n" + err;
    }
    if (!problem.empty()) {
      ++b.failures;
      ADD_FAILURE() << "[" << batch << "] " << c.name << ": " << problem << "\n    request: " << printable(c.bytes, 200);
    }
  }
  std::cout << "[ batch    ] " << batch << ": " << b.requests << " malformed requests, " << b.failures << " failed, "
            << b.crashes << " crashed the server\n";
  std::string why;
  EXPECT_TRUE(t.healthy(&why)) << "after the " << batch << " batch: " << why;
  return b;
}

std::string deep_arrays(std::size_t levels) { return std::string(levels, '[') + std::string(levels, ']'); }
std::string deep_objects(std::size_t levels) {
  std::string s;
  s.reserve(levels * 6 + 1);
  for (std::size_t i = 0; i < levels; ++i) s += "{\"a\":";
  s += "1";
  s += std::string(levels, '}');
  return s;
}

// The body of a response must not leak files from outside the web root or the data dir.
std::string no_leak(const HttpResult& r, const std::string& token) {
  for (const std::string& secret : {kSecret, std::string("root:x:0:0"), std::string("SQLite format"), token})
    if (!secret.empty() && r.body.find(secret) != std::string::npos) return "the body leaks '" + secret.substr(0, 12) + "…'";
  return "";
}

// ---------------------------------------------------------------- the batches

std::vector<Case> request_line_cases(const Ctx& c) {
  const std::string H = c.host_line();
  return {
      {"not HTTP at all", "GARBAGE\r\n\r\n", {400}},
      {"method only", "GET\r\n" + H + "\r\n", {400}},
      {"HTTP/0.9 request", "GET /\r\n\r\n", {400}},
      {"request line without CRLF", "GET /api/health HTTP/1.1", {400}, true},
      {"extra token after the version", "GET /api/health HTTP/1.1 extra\r\n" + H + "\r\n", {400}},
      {"two spaces after the method", "GET  /api/health HTTP/1.1\r\n" + H + "\r\n", {400}},
      {"two spaces before the version", "GET /api/health  HTTP/1.1\r\n" + H + "\r\n", {400}},
      {"trailing space after the version", "GET /api/health HTTP/1.1 \r\n" + H + "\r\n", {400}},
      {"tab as separator", "GET\t/api/health\tHTTP/1.1\r\n" + H + "\r\n", {400}},
      {"lower-case protocol name", "GET /api/health http/1.1\r\n" + H + "\r\n", {400}},
      {"version without minor", "GET /api/health HTTP/1\r\n" + H + "\r\n", {400}},
      {"version with three parts", "GET /api/health HTTP/1.1.1\r\n" + H + "\r\n", {400}},
      {"version with letters", "GET /api/health HTTP/x.y\r\n" + H + "\r\n", {400}},
      {"unsupported major version 9", "GET /api/health HTTP/9.9\r\n" + H + "\r\n", {400, 505}},
      {"HTTP/2.0 over plain HTTP/1 framing", "GET /api/health HTTP/2.0\r\n" + H + "\r\n", {400, 505}},
      {"lower-case method", "get /api/health HTTP/1.1\r\n" + H + "\r\n", {400, 405, 501}},
      {"unknown method", "FROB /api/health HTTP/1.1\r\n" + H + "\r\n", {400, 405, 501}},
      {"control character in the method", "G\x01T /api/health HTTP/1.1\r\n" + H + "\r\n", {400}},
      {"invalid UTF-8 in the method", "GET\xff /api/health HTTP/1.1\r\n" + H + "\r\n", {400}},
      {"8 KB method", std::string(8192, 'A') + " /api/health HTTP/1.1\r\n" + H + "\r\n", {400, 405, 431, 501}},
      {"target without a leading slash", "GET api/health HTTP/1.1\r\n" + H + "\r\n", {400, 404}},
      {"asterisk target on GET", "GET * HTTP/1.1\r\n" + H + "\r\n", {400, 404}},
      {"absolute-form target naming a foreign host", "GET http://evil.example/api/health HTTP/1.1\r\n" + H + "\r\n", {400, 403, 404}},
      {"control character in the target", "GET /api/he\x01lth HTTP/1.1\r\n" + H + "\r\n", {400}},
      {"NUL in the target", std::string("GET /api/he\0lth HTTP/1.1\r\n", 26) + H + "\r\n", {400}},
      {"DEL in the target", "GET /api/he\x7flth HTTP/1.1\r\n" + H + "\r\n", {400}},
      {"70 KB target", "GET /" + std::string(70000, 'a') + " HTTP/1.1\r\n" + H + "\r\n", {400, 414, 431}},
      {"only empty lines", "\r\n\r\n\r\n", {400}, true},
      {"a TLS ClientHello", std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11) + std::string(64, '\x11'), {400}, true},
      {"NUL before the request line", std::string("\0GET /api/health HTTP/1.1\r\n", 27) + H + "\r\n", {400}},
      {"CR without LF after the request line", "GET /api/health HTTP/1.1\r" + H + "\r\n", {400}},
      {"header section never ends", "GET /api/health HTTP/1.1\r\n" + H + "X-A: b\r\n", {400}, true},
  };
}

std::vector<Case> header_cases(const Ctx& c) {
  const std::string H = c.host_line();
  auto get = [&](const std::string& headers) { return "GET /api/health HTTP/1.1\r\n" + H + headers + "\r\n"; };
  std::string many;
  for (int i = 0; i < 2000; ++i) many += "X-Filler-" + std::to_string(i) + ": " + std::string(30, 'f') + "\r\n";
  return {
      {"header line without a colon", get("NoColonHere\r\n"), {400}},
      {"space inside a header name", get("Bad Name: x\r\n"), {400}},
      {"space before the colon", get("X-Name : x\r\n"), {400}},
      {"empty header name", get(": no-name\r\n"), {400}},
      {"separator character in a header name", get("X(a): x\r\n"), {400}},
      {"invalid UTF-8 in a header name", get("X-\xff: x\r\n"), {400}},
      {"obsolete line folding", get("X-A: a\r\n folded\r\n"), {200, 400}},
      {"NUL in a header value", get(std::string("X-A: a\0b\r\n", 10)), {400}},
      {"control character in a header value", get("X-A: a\x01z\r\n"), {400}},
      {"bare CR in a header value", get("X-A: a\rb\r\n"), {400}},
      {"DEL in a header value", get("X-A: a\x7f\r\n"), {200, 400}},
      {"70 KB header value", get("X-Big: " + std::string(70000, 'h') + "\r\n"), {431}},
      {"2000 headers (80 KB)", get(many), {431}},
      {"header section cut off mid-name, then end of stream", "GET /api/health HTTP/1.1\r\n" + H + "X-Na", {400}, true},
      {"HTTP/1.1 without Host", "GET /api/health HTTP/1.1\r\n\r\n", {400}},
      {"two Host headers", "GET /api/health HTTP/1.1\r\n" + H + "Host: evil.example\r\n\r\n", {400, 403}},
      {"empty Host", "GET /api/health HTTP/1.1\r\nHost:\r\n\r\n", {400, 403}},
      {"invalid UTF-8 in Host", "GET /api/health HTTP/1.1\r\nHost: \xff\xfe\r\n\r\n", {400, 403}},
      {"space inside Host", "GET /api/health HTTP/1.1\r\nHost: local host\r\n\r\n", {400, 403}},
      {"Host with userinfo", "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1:1@evil.example\r\n\r\n", {400, 403}},
      {"Bearer with invalid UTF-8", req(c, "POST", "/api/sessions", json_ct() + "Authorization: Bearer \xff\xfe\r\n", "{}"), {401}},
      {"Bearer without a token", req(c, "POST", "/api/sessions", json_ct() + "Authorization: Bearer\r\n", "{}"), {401}},
      {"60 KB bearer token", req(c, "POST", "/api/sessions", json_ct() + "Authorization: Bearer " + std::string(60000, 't') + "\r\n", "{}"), {401, 431}},
      {"Expect: 100-continue and no body, then end of stream",
       "POST /api/sessions HTTP/1.1\r\n" + H + json_ct() + c.bearer() + "Expect: 100-continue\r\nContent-Length: 100\r\n\r\n", {400}, true},
      {"unknown expectation", get("Expect: teapot\r\n"), {200, 417}},
  };
}

std::vector<Case> framing_cases(const Ctx& c) {
  const std::string H = c.host_line();
  const std::string valid = R"({"participant": "P-framing"})";
  auto post = [&](const std::string& headers, const std::string& body) {
    return "POST /api/sessions HTTP/1.1\r\n" + H + json_ct() + c.bearer() + headers + "\r\n" + body;
  };
  auto chunked = [&](const std::string& body) { return post("Transfer-Encoding: chunked\r\n", body); };
  auto hex = [](std::size_t n) {
    char b[32];
    std::snprintf(b, sizeof b, "%zx", n);
    return std::string(b);
  };
  const std::string one_chunk = hex(valid.size()) + "\r\n" + valid + "\r\n";
  return {
      {"negative Content-Length", post("Content-Length: -1\r\n", valid), {400}},
      {"non-numeric Content-Length", post("Content-Length: abc\r\n", valid), {400}},
      {"fractional Content-Length", post("Content-Length: 1.5\r\n", valid), {400}},
      {"Content-Length with a plus sign", post("Content-Length: +27\r\n", valid), {400}},
      {"hexadecimal Content-Length", post("Content-Length: 0x1b\r\n", valid), {400}},
      {"empty Content-Length", post("Content-Length:\r\n", valid), {400}},
      {"Content-Length beyond 64 bits", post("Content-Length: 99999999999999999999999\r\n", valid), {400, 413}},
      {"Content-Length of 2^64-1", post("Content-Length: 18446744073709551615\r\n", valid), {400, 413}},
      {"Content-Length above the body limit", post("Content-Length: 100000000\r\n", ""), {413}},
      {"two different Content-Lengths", post("Content-Length: 27\r\nContent-Length: 28\r\n", valid), {400}},
      {"a list of different Content-Lengths", post("Content-Length: 27, 28\r\n", valid), {400}},
      {"body shorter than Content-Length, then end of stream", post("Content-Length: 100\r\n", valid), {400}, true},
      {"Content-Length and chunked", post("Content-Length: 27\r\nTransfer-Encoding: chunked\r\n", one_chunk + "0\r\n\r\n"), {400}},
      {"chunked and Content-Length", post("Transfer-Encoding: chunked\r\nContent-Length: 27\r\n", one_chunk + "0\r\n\r\n"), {400}},
      {"Transfer-Encoding gzip", post("Transfer-Encoding: gzip\r\n", valid), {501}},
      {"Transfer-Encoding gzip, chunked", post("Transfer-Encoding: gzip, chunked\r\n", one_chunk + "0\r\n\r\n"), {501}},
      {"Transfer-Encoding chunked, gzip", post("Transfer-Encoding: chunked, gzip\r\n", valid), {400, 501}},
      {"Transfer-Encoding identity", post("Transfer-Encoding: identity\r\n", valid), {400, 501}},
      {"Transfer-Encoding x-custom", post("Transfer-Encoding: x-custom\r\n", valid), {501}},
      {"Transfer-Encoding chunked twice in one header", post("Transfer-Encoding: chunked, chunked\r\n", one_chunk + "0\r\n\r\n"), {400, 501}},
      {"two Transfer-Encoding headers", post("Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n", one_chunk + "0\r\n\r\n"), {400, 501}},
      // An empty field names no coding: the request has no body framing (a bodyless POST, whose
      // bytes then read as a bad second request) or is refused.
      {"empty Transfer-Encoding", post("Transfer-Encoding:\r\n", valid), {201, 400, 501}},
      {"invalid UTF-8 Transfer-Encoding", post("Transfer-Encoding: \xff\r\n", valid), {400, 501}},
      {"chunk size not hex", chunked("zz\r\n" + valid + "\r\n0\r\n\r\n"), {400}},
      {"chunk size beyond 64 bits", chunked("FFFFFFFFFFFFFFFFFFFFFF\r\n" + valid + "\r\n0\r\n\r\n"), {400, 413}},
      {"chunk size above the body limit", chunked("10000000\r\n" + valid), {413}},
      {"negative chunk size", chunked("-1b\r\n" + valid + "\r\n0\r\n\r\n"), {400}},
      {"chunk size with leading space", chunked(" 1b\r\n" + valid + "\r\n0\r\n\r\n"), {400}},
      {"chunk data longer than its size", chunked("5\r\nhelloEXTRA\r\n0\r\n\r\n"), {400}},
      {"chunk data shorter than its size, then end of stream", chunked("ff\r\n" + valid), {400}, true},
      {"no last chunk, then end of stream", chunked(one_chunk), {400}, true},
      {"malformed chunk extension", chunked(hex(valid.size()) + ";=\r\n" + valid + "\r\n0\r\n\r\n"), {400}},
      {"70 KB chunk extension", chunked(hex(valid.size()) + ";x=" + std::string(70000, 'e') + "\r\n" + valid + "\r\n0\r\n\r\n"), {400, 431}},
      {"trailer field value over 64 KiB", chunked(one_chunk + "0\r\nX-Trailer: " + std::string(70000, 't') + "\r\n\r\n"), {400, 431}},
      {"trailer field name over 64 KiB", chunked(one_chunk + "0\r\nX-" + std::string(70000, 'n') + ": v\r\n\r\n"), {400, 431}},
      {"trailer of 5 fields × 20 KB", chunked(one_chunk + "0\r\n" + [] {
                                                std::string t;
                                                for (int i = 0; i < 5; ++i) t += "X-T" + std::to_string(i) + ": " + std::string(20000, 'x') + "\r\n";
                                                return t;
                                              }() + "\r\n"),
       {400, 431}},
      {"trailer line without a colon", chunked(one_chunk + "0\r\nnot a trailer\r\n\r\n"), {400}},
      {"trailer never ends, then end of stream", chunked(one_chunk + "0\r\nX-T: v\r\n"), {400}, true},
  };
}

std::vector<Case> json_cases(const Ctx& c) {
  auto post = [&](const std::string& target, const std::string& body, const std::string& method = "POST") {
    return req(c, method, target, json_ct() + c.bearer(), body);
  };
  const std::string deep = deep_arrays(100000);  // 100,000 levels, 200 KB (the reported crash)
  const std::string deep_obj = deep_objects(100000);
  const std::string deep_field = R"({"participant": "P", "metadata": )" + deep + "}";
  const std::string depth70 = R"({"participant": "P", "metadata": )" + deep_objects(70) + "}";
  return {
      {"truncated object", post("/api/sessions", "{\"participant\": "), {400}},
      {"trailing garbage", post("/api/sessions", "{}x"), {400}},
      {"array instead of object", post("/api/sessions", "[1,2]"), {400}},
      {"null body", post("/api/sessions", "null"), {400}},
      {"string body", post("/api/sessions", "\"participant\""), {400}},
      {"NaN literal", post("/api/sessions", R"({"participant": NaN})"), {400}},
      {"number overflow 1e999999", post("/api/sessions", R"({"participant": 1e999999})"), {400}},
      {"400-digit integer", post("/api/sessions", "{\"participant\": " + std::string(400, '9') + "}"), {400}},
      {"lone surrogate escape", post("/api/sessions", R"({"participant": "\ud800"})"), {400}},
      {"UTF-16 body", post("/api/sessions", std::string("{\0}\0", 4)), {400}},
      {"single quotes", post("/api/sessions", "{'participant': 'P'}"), {400}},
      {"comment in JSON", post("/api/sessions", "{/* c */ \"participant\": \"P\"}"), {400}},
      {"wrong content type", req(c, "POST", "/api/sessions", "Content-Type: text/plain\r\n" + c.bearer(), "{}"), {415}},
      {"deep arrays (100k levels) as the body", post("/api/sessions", deep), {400}},
      {"deep objects (100k levels) as the body", post("/api/sessions", deep_obj), {400}},
      {"deep arrays inside a field", post("/api/sessions", deep_field), {400}},
      {"nesting 70 levels (over the limit of 64)", post("/api/sessions", depth70), {400}},
      {"deep arrays on PUT /api/config", post("/api/config", deep, "PUT"), {400}},
      {"deep objects on PUT /api/config", post("/api/config", deep_obj, "PUT"), {400}},
      {"deep objects on PUT /api/sessions/{id}", post("/api/sessions/s-x", deep_obj, "PUT"), {400, 404}},
      {"deep objects on PUT /api/scenarios/{name}", post("/api/scenarios/deep", deep_obj, "PUT"), {400}},
      {"deep objects on POST /api/scenarios/{name}/run", post("/api/scenarios/none/run", deep_obj), {400}},
      {"deep objects on PUT /api/control/sensitivity", post("/api/control/sensitivity", deep_obj, "PUT"), {400}},
      {"deep objects on POST /api/control/arm", post("/api/control/arm", deep_obj), {400}},
      {"deep objects on POST /api/studies", post("/api/studies", deep_obj), {400}},
      {"deep arrays on POST /api/participant/{token}/answers", post("/api/participant/x/answers", deep), {400}},
      {"deep objects on POST /api/participant/{token}/comment", post("/api/participant/x/comment", deep_obj), {400}},
      {"deep objects on POST /api/motion/demonstrations", post("/api/motion/demonstrations", deep_obj), {400}},
      {"deep objects on POST /api/motion/retrain", post("/api/motion/retrain", deep_obj), {400}},
      {"deep objects on POST /api/survey-videos", post("/api/survey-videos", deep_obj), {400}},
      {"deep objects on POST /api/sessions/{id}/surveys", post("/api/sessions/s-x/surveys", deep_obj), {400, 404}},
      {"deep JSON in a multipart scenario part",
       req(c, "PUT", "/api/scenarios/deep", c.bearer() + "Content-Type: multipart/form-data; boundary=BB\r\n",
           "--BB\r\nContent-Disposition: form-data; name=\"scenario\"\r\n\r\n" + deep_obj + "\r\n--BB--\r\n"),
       {400}},
  };
}

// config/scenarios/dog_bark.json with its sound replaced by `file` (spliced in as raw text, so it
// may carry bytes that are not UTF-8): a scenario that passes validation up to the file check.
std::string scenario_with_sound(const std::string& file) {
  std::ifstream in(source_dir() / "config" / "scenarios" / "dog_bark.json");
  json doc = json::parse(in, nullptr, false);
  if (doc.is_discarded()) return "{}";
  doc.erase("name");  // it is PUT under another name ("ok"), which takes it from the URL
  doc["sound"]["file"] = "@FILE@";
  std::string text = doc.dump();
  text.replace(text.find("@FILE@"), 6, file);
  return text;
}

// Invalid UTF-8 anywhere a handler could quote it back: every {param} route, query keys and
// values, headers and bodies. The 4xx must still be valid JSON.
std::vector<Case> utf8_cases(const Ctx& c) {
  const std::string A = c.bearer();
  const Statuses nf = {400, 404};
  auto get = [&](const std::string& target, bool auth = false) { return req(c, "GET", target, auth ? A : ""); };
  auto send = [&](const std::string& method, const std::string& target, const std::string& body = "") {
    return req(c, method, target, A + (body.empty() ? "" : json_ct()), body);
  };
  return {
      {"GET /api/trials/%FF", get("/api/trials/%FF"), nf},
      {"GET /api/trials/%FF/media", get("/api/trials/%FF/media"), nf},
      {"GET /api/trials/t-1/media/%FF", get("/api/trials/t-1/media/%FF"), nf},
      {"GET /api/trials/%FF/video", get("/api/trials/%FF/video"), nf},
      {"POST /api/trials/%FF/video", send("POST", "/api/trials/%FF/video"), {400, 404, 409}},
      {"GET /api/scenarios/%FF", get("/api/scenarios/%FF"), nf},
      {"PUT /api/scenarios/%FF", send("PUT", "/api/scenarios/%FF", "{}"), nf},
      {"DELETE /api/scenarios/%FF", send("DELETE", "/api/scenarios/%FF"), nf},
      {"POST /api/scenarios/%FF/run", send("POST", "/api/scenarios/%FF/run", "{}"), nf},
      {"GET /api/scenarios/%FF/files/a.wav", get("/api/scenarios/%FF/files/a.wav"), nf},
      {"GET /api/scenarios/ok/files/%FF", get("/api/scenarios/ok/files/%FF"), nf},
      {"GET /api/sessions/%FF", get("/api/sessions/%FF"), nf},
      {"PUT /api/sessions/%FF", send("PUT", "/api/sessions/%FF", "{}"), nf},
      {"POST /api/sessions/%FF/activate", send("POST", "/api/sessions/%FF/activate"), nf},
      {"POST /api/sessions/%FF/end", send("POST", "/api/sessions/%FF/end"), nf},
      {"POST /api/sessions/%FF/surveys", send("POST", "/api/sessions/%FF/surveys", R"({"answers": {}})"), nf},
      {"GET /api/motion/demonstrations/%FF", get("/api/motion/demonstrations/%FF"), nf},
      {"DELETE /api/motion/demonstrations/%FF", send("DELETE", "/api/motion/demonstrations/%FF"), nf},
      {"GET /api/motion/retrain/%FF", get("/api/motion/retrain/%FF"), nf},
      {"GET /api/survey-videos/%FF", get("/api/survey-videos/%FF"), nf},
      {"GET /api/survey-videos/%FF/file", get("/api/survey-videos/%FF/file"), nf},
      {"GET /api/instruments/%FF", get("/api/instruments/%FF", true), nf},
      {"GET /api/studies/%FF", get("/api/studies/%FF", true), nf},
      {"GET /api/studies/%FF/participants", get("/api/studies/%FF/participants", true), nf},
      {"POST /api/studies/%FF/participants", send("POST", "/api/studies/%FF/participants", R"({"group": "a"})"), nf},
      {"GET /api/studies/%FF/results", get("/api/studies/%FF/results", true), nf},
      {"GET /api/studies/%FF/export", get("/api/studies/%FF/export", true), nf},
      {"GET /api/participant/%FF", get("/api/participant/%FF"), nf},
      {"POST /api/participant/%FF/consent", send("POST", "/api/participant/%FF/consent"), nf},
      {"POST /api/participant/%FF/answers", send("POST", "/api/participant/%FF/answers", R"({"item": "a", "value": 1})"), {400, 404, 422}},
      {"POST /api/participant/%FF/comment", send("POST", "/api/participant/%FF/comment", R"({"text": "x"})"), {400, 404, 422}},
      {"POST /api/participant/%FF/submit", send("POST", "/api/participant/%FF/submit"), nf},
      {"GET /study/%FF", get("/study/%FF"), nf},
      {"GET /%FF (static files)", get("/%FF"), nf},
      {"GET /assets/%FF.js", get("/assets/%FF.js"), nf},
      {"GET /api/%FF (no such route)", get("/api/%FF"), nf},
      {"invalid two-byte sequence %C3%28", get("/api/trials/%C3%28"), nf},
      {"truncated three-byte sequence %E2%82", get("/api/trials/%E2%82"), nf},
      {"UTF-16 surrogate %ED%A0%80", get("/api/trials/%ED%A0%80"), nf},
      {"overlong slash %C0%AF", get("/api/trials/%C0%AF"), nf},
      {"five-byte sequence %F8%88%80%80%80", get("/api/trials/%F8%88%80%80%80"), nf},
      {"raw 0xFF byte in an API path", get("/api/trials/\xff"), nf},
      {"raw 0xFF byte in a static path", get("/\xff"), nf},
      {"query key %ff", get("/api/trials?%ff=1"), {400}},
      {"raw 0xFF in a query key", get("/api/trials?\xff=1"), {400}},
      {"query value %ff for a filter", get("/api/trials?session=%ff"), {200, 400}},
      {"query value %ff naming a scenario on trigger",
       req(c, "POST", "/api/trigger?azimuth_deg=10&scenario=%ff", A + "Content-Type: audio/wav\r\n", "RIFF"), {400, 404}},
      {"CSV group %ff on /api/analyze", req(c, "POST", "/api/analyze?group=%ff", A + "Content-Type: text/csv\r\n", "g,q1\na,1\nb,2\n"), {400, 422}},
      {"invalid UTF-8 inside a CSV", req(c, "POST", "/api/analyze?group=g", A + "Content-Type: text/csv\r\n", "g,q\xff\na,1\nb,x\xfe\n"), {400, 422}},
      {"raw 0xFF body to /api/participant/{token}/answers", req(c, "POST", "/api/participant/abc/answers", json_ct(), "\xff"), {400}},
      {"raw 0xFF body to /api/participant/{token}/comment", req(c, "POST", "/api/participant/abc/comment", json_ct(), "\xff\xfe"), {400}},
      {"invalid UTF-8 inside a JSON string (answers)", req(c, "POST", "/api/participant/abc/answers", json_ct(), "{\"item\": \"\xff\", \"value\": 1}"), {400}},
      {"raw 0xFF body to POST /api/studies", send("POST", "/api/studies", "\xff"), {400}},
      {"invalid UTF-8 in a session field", send("POST", "/api/sessions", "{\"participant\": \"\xff\"}"), {400}},
      {"invalid UTF-8 key in PUT /api/config", send("PUT", "/api/config", "{\"a\xff\": 1}"), {400}},
      {"invalid UTF-8 value in PUT /api/config", send("PUT", "/api/config", "{\"log\": {\"level\": \"\xc0\"}}"), {400}},
      {"unknown config key with a valid non-ASCII name", send("PUT", "/api/config", R"({"\u00ff": 1})"), {400, 422}},
      {"invalid UTF-8 Content-Type (echoed by 415)", req(c, "POST", "/api/sessions", A + "Content-Type: \xff\xfe\r\n", "{}"), {400, 415}},
      {"invalid UTF-8 Content-Type on trigger", req(c, "POST", "/api/trigger?azimuth_deg=1", A + "Content-Type: \xff/x\r\n", "RIFF"), {400, 415}},
      {"invalid UTF-8 multipart boundary",
       req(c, "PUT", "/api/scenarios/ok", A + "Content-Type: multipart/form-data; boundary=\xff\r\n", "--\xff\r\n\r\n--\xff--\r\n"), {400}},
      {"invalid UTF-8 uploaded file name (a valid scenario)",
       req(c, "PUT", "/api/scenarios/ok", A + "Content-Type: multipart/form-data; boundary=BB\r\n",
           "--BB\r\nContent-Disposition: form-data; name=\"scenario\"\r\n\r\n" + scenario_with_sound("a.wav") +
               "\r\n--BB\r\nContent-Disposition: form-data; name=\"\xff\"; filename=\"\xff.wav\"\r\nContent-Type: audio/wav\r\n\r\nRIFF\r\n--BB--\r\n"),
       {400}},
      {"invalid UTF-8 multipart part name and filename (an invalid scenario)",
       req(c, "PUT", "/api/scenarios/ok", A + "Content-Type: multipart/form-data; boundary=BB\r\n",
           "--BB\r\nContent-Disposition: form-data; name=\"scenario\"\r\n\r\n{}\r\n"
           "--BB\r\nContent-Disposition: form-data; name=\"\xff\"; filename=\"\xff.wav\"\r\nContent-Type: audio/wav\r\n\r\nRIFF\r\n--BB--\r\n"),
       {400, 422}},
      {"invalid UTF-8 multipart header line",
       req(c, "PUT", "/api/scenarios/ok", A + "Content-Type: multipart/form-data; boundary=BB\r\n",
           "--BB\r\n\xff\xfe no colon\r\n\r\n{}\r\n--BB--\r\n"),
       {400}},
      {"invalid UTF-8 in a scenario's file reference", send("PUT", "/api/scenarios/ok", "{\"sound\": {\"file\": \"\xff.wav\"}}"), {400}},
      {"a valid scenario naming a missing non-ASCII file", send("PUT", "/api/scenarios/ok", scenario_with_sound("x\\u00ff\\u0000.wav")), {400}},
      {"a valid scenario naming a file with invalid UTF-8", send("PUT", "/api/scenarios/ok", scenario_with_sound("x\xff.wav")), {400}},
      {"an invalid scenario naming a non-ASCII file", send("PUT", "/api/scenarios/ok", R"({"sound": {"file": "\u00ff.wav"}})"), {400, 422}},
  };
}

std::vector<Case> traversal_cases(const Ctx& c, const std::string& token) {
  const Statuses s = {400, 404};
  std::vector<std::pair<std::string, std::string>> targets = {
      {"dot-dot segments", "/../../etc/passwd"},
      {"encoded dot-dot segments", "/%2e%2e/%2e%2e/etc/passwd"},
      {"encoded slashes", "/..%2f..%2fetc%2fpasswd"},
      {"encoded dots and slashes to a sibling file", "/%2e%2e%2fsecret.txt"},
      {"dot-dot then the sibling file", "/..%2fsecret.txt"},
      {"dot-dot below a subfolder", "/assets/../../secret.txt"},
      {"double-encoded dot-dot", "/%252e%252e/secret.txt"},
      {"encoded backslashes", "/..%5c..%5csecret.txt"},
      {"mixed dot and encoded dot", "/.%2e/secret.txt"},
      {"NUL before an extension", "/index.html%00.txt"},
      {"overlong UTF-8 dots", "/%c0%ae%c0%ae/secret.txt"},
      {"double slash to an absolute path", "//etc/passwd"},
      {"to the data dir's token", "/..%2fdata%2foperator_token"},
      {"many dot-dots below assets", "/assets/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd"},
      {"media name with encoded dot-dots", "/api/trials/t-1/media/..%2f..%2fstartle.db"},
      {"media name dot-dot", "/api/trials/t-1/media/%2e%2e"},
      {"trial id with encoded dot-dots", "/api/trials/..%2f..%2foperator_token/media"},
      {"trial id dot-dot", "/api/trials/%2e%2e/media/operator_token"},
      {"scenario file with encoded dot-dots", "/api/scenarios/x/files/..%2f..%2f..%2foperator_token"},
      {"scenario name with encoded dot-dots", "/api/scenarios/..%2f..%2f..%2fdata/files/operator_token"},
      {"survey video id with encoded dot-dots", "/api/survey-videos/..%2f..%2fstartle.db/file"},
      {"demonstration id with encoded dot-dots", "/api/motion/demonstrations/..%2f..%2f..%2foperator_token"},
      {"study page with encoded dot-dots", "/study/..%2f..%2f..%2fsecret.txt"},
      {"study page dot-dot", "/study/%2e%2e"},
  };
  std::vector<Case> out;
  for (const auto& [name, target] : targets)
    out.push_back({name, req(c, "GET", target), s, false, [token](const HttpResult& r) { return no_leak(r, token); }});
  return out;
}

std::vector<Case> range_cases(const Ctx& c) {
  auto get = [&](const std::string& range, const std::string& file = "/assets/clip.bin") {
    return req(c, "GET", file, "Range: " + range + "\r\n");
  };
  auto content_range = [](const HttpResult& r) -> std::string {
    if (r.status == 416 && r.header("content-range") != "bytes */1000")
      return "416 without 'Content-Range: bytes */1000' (got '" + r.header("content-range") + "')";
    return "";
  };
  std::string many = "bytes=";
  for (int i = 0; i < 2000; ++i) many += std::to_string(i) + "-" + std::to_string(i) + ",";
  many.pop_back();
  std::vector<Case> out = {
      {"first byte beyond the end", get("bytes=999999-"), {416}},
      {"first byte at the size", get("bytes=1000-"), {416}},
      {"last before first", get("bytes=5-2"), {416}},
      {"unknown unit", get("lines=0-1"), {416}},
      {"two ranges", get("bytes=0-1,3-4"), {416}},
      {"letters", get("bytes=a-b"), {416}},
      {"zero-length suffix", get("bytes=-0"), {416}},
      {"dash only", get("bytes=-"), {416}},
      {"empty range set", get("bytes="), {416}},
      {"first byte 2^64-1", get("bytes=18446744073709551615-"), {416}},
      {"last byte beyond 64 bits", get("bytes=0-99999999999999999999"), {206, 416}},
      {"suffix beyond 64 bits", get("bytes=-99999999999999999999"), {206, 416}},
      {"double dash", get("bytes=--1"), {416}},
      {"three numbers", get("bytes=1-2-3"), {416}},
      {"trailing comma", get("bytes=0-1,"), {416}},
      {"2000 ranges", get(many), {416}},
      {"invalid UTF-8 range", get("bytes=\xff-\xfe"), {416}},
  };
  for (auto& k : out) k.check = content_range;
  out.push_back({"any range of an empty file", get("bytes=0-", "/assets/empty.bin"), {416}});
  out.push_back({"suffix range of an empty file", get("bytes=-5", "/assets/empty.bin"), {416}});
  out.push_back({"range on missing media", get("bytes=0-1", "/api/trials/t-missing/media/view0.jpg"), {404}});
  return out;
}

std::vector<Case> query_cases(const Ctx& c) {
  const std::string A = c.bearer();
  auto get = [&](const std::string& target) { return req(c, "GET", target); };
  auto trigger = [&](const std::string& query) {
    return req(c, "POST", "/api/trigger?" + query, A + "Content-Type: audio/wav\r\n", "RIFF....");
  };
  std::string many = "/api/trials?";
  for (int i = 0; i < 12000; ++i) many += "x=1&";
  return {
      {"bad escape in a key", get("/api/trials?%zz=1"), {400}},
      {"bad escape in a value", get("/api/trials?session=%zz"), {400}},
      {"truncated escape", get("/api/trials?session=%2"), {400}},
      {"limit beyond 64 bits", get("/api/trials?limit=99999999999999999999"), {400}},
      {"negative limit", get("/api/trials?limit=-1"), {400}},
      {"limit in exponent form", get("/api/trials?limit=1e3"), {400}},
      {"empty limit", get("/api/trials?limit="), {400}},
      {"NUL limit", get("/api/trials?limit=%00"), {400}},
      {"negative offset", get("/api/trials?offset=-5"), {400}},
      {"key without value", get("/api/trials?colour"), {400}},
      {"empty keys", get("/api/trials?=&=&&"), {200, 400}},
      {"repeated key, last one bad", get("/api/trials?limit=1&limit=abc"), {400}},
      {"12000 parameters", get(many), {400, 414, 431}},
      {"bad escape on the demonstrations list", get("/api/motion/demonstrations?fear_class=%zz"), {400}},
      {"azimuth not a number", trigger("azimuth_deg=abc"), {400}},
      {"azimuth overflow", trigger("azimuth_deg=1e999"), {400}},
      {"azimuth NaN", trigger("azimuth_deg=nan"), {400}},
      {"negative seed", trigger("azimuth_deg=10&seed=-1"), {400}},
      {"seed beyond 64 bits", trigger("azimuth_deg=10&seed=99999999999999999999999"), {400}},
      {"bad escape on trigger", trigger("azimuth_deg=%zz"), {400}},
      {"analyze without group", req(c, "POST", "/api/analyze?grp=g", A + "Content-Type: text/csv\r\n", "g,q\na,1\n"), {400}},
  };
}

// The Host allowlist (DNS rebinding) and the token only in Authorization.
std::vector<Case> host_and_token_cases(const Ctx& c) {
  auto with_host = [&](const std::string& host, const std::string& method = "GET", const std::string& target = "/api/health",
                       const std::string& headers = "", const std::string& body = "") {
    std::string h = headers;
    if (!body.empty()) h += "Content-Length: " + std::to_string(body.size()) + "\r\n";
    return method + " " + target + " HTTP/1.1\r\nHost: " + host + "\r\n" + h + "\r\n" + body;
  };
  const std::string J = json_ct();
  return {
      {"Host evil.example", with_host("evil.example"), {403}},
      {"Host evil.example:8080", with_host("evil.example:8080"), {403}},
      {"Host 127.0.0.1.evil.example", with_host("127.0.0.1.evil.example"), {403}},
      {"Host localhost.evil.example", with_host("localhost.evil.example"), {403}},
      {"Host evil.example for a static file", with_host("evil.example", "GET", "/"), {403}},
      {"Host evil.example with the operator token", with_host("evil.example", "POST", "/api/sessions", J + c.bearer(), "{}"), {403}},
      {"Host evil.example reading the config", with_host("evil.example", "GET", "/api/config"), {403}},
      {"token in the URL on POST /api/sessions", req(c, "POST", "/api/sessions?token=" + c.token, J, "{}"), {401}},
      {"token in the URL on GET /api/auth", req(c, "GET", "/api/auth?token=" + c.token), {401}},
      {"token in the URL on PUT /api/config", req(c, "PUT", "/api/config?token=" + c.token, J, R"({"log": {"level": "info"}})"), {401}},
      {"token in the URL on POST /api/control/arm", req(c, "POST", "/api/control/arm?token=" + c.token), {401}},
      {"token in the URL on GET /api/studies", req(c, "GET", "/api/studies?token=" + c.token), {401}},
  };
}

std::string upgrade(const Ctx& c, const std::string& target, const std::string& extra = "", bool key = true, bool version = true,
                    const std::string& method = "GET", const std::string& http = "HTTP/1.1", const std::string& host = "") {
  std::string r = method + " " + target + " " + http + "\r\nHost: " + (host.empty() ? c.authority : host) +
                  "\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n";
  if (version) r += "Sec-WebSocket-Version: 13\r\n";
  if (key) r += "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
  return r + extra + "\r\n";
}

std::vector<Case> ws_upgrade_cases(const Ctx& c) {
  auto plain = [&](const std::string& headers) {
    return "GET /ws HTTP/1.1\r\n" + c.host_line() + headers + "\r\n";
  };
  return {
      {"no Sec-WebSocket-Key", upgrade(c, "/ws", "", false), {400}},
      {"Sec-WebSocket-Key not 16 bytes", upgrade(c, "/ws", "Sec-WebSocket-Key: abc\r\n", false), {400}},
      {"60 KB Sec-WebSocket-Key", upgrade(c, "/ws", "Sec-WebSocket-Key: " + std::string(60000, 'k') + "\r\n", false), {400, 431}},
      {"Sec-WebSocket-Version 12", upgrade(c, "/ws", "Sec-WebSocket-Version: 12\r\n", true, false), {400, 426}},
      {"no Sec-WebSocket-Version", upgrade(c, "/ws", "", true, false), {400, 426}},
      {"invalid UTF-8 Sec-WebSocket-Version", upgrade(c, "/ws", "Sec-WebSocket-Version: \xff\r\n", true, false), {400, 426}},
      {"Upgrade token with invalid UTF-8", plain("Connection: Upgrade\r\nUpgrade: websocket\xff\r\nSec-WebSocket-Version: 13\r\n"), {400, 426}},
      {"Connection: Upgrade without Upgrade", plain("Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"), {400, 426}},
      {"upgrade with POST", upgrade(c, "/ws", "Content-Length: 0\r\n", true, true, "POST"), {400, 405}},
      {"upgrade over HTTP/1.0", upgrade(c, "/ws", "", true, true, "GET", "HTTP/1.0"), {400, 426}},
      {"raw 0xFF in the upgrade path", upgrade(c, "/ws\xff"), {400, 404}},
      {"raw 0xFF path below /ws", upgrade(c, "/ws/\xff\xfe"), {400, 404}},
      {"encoded 0xFF in the upgrade path", upgrade(c, "/ws%ff"), {400, 404}},
      {"raw 0xFF as the whole upgrade path", upgrade(c, "/\xff"), {400, 404}},
      {"raw 0xFF in the upgrade query", upgrade(c, "/ws?\xff=1"), {101, 400}},
      {"Origin with invalid UTF-8", upgrade(c, "/ws", "Origin: \xff\r\n"), {400, 403}},
      {"Origin host with invalid UTF-8", upgrade(c, "/ws", "Origin: http://\xff\xfe\r\n"), {400, 403}},
      {"foreign Origin", upgrade(c, "/ws", "Origin: http://evil.example\r\n"), {403}},
      {"Origin null", upgrade(c, "/ws", "Origin: null\r\n"), {403}},
      {"60 KB Origin", upgrade(c, "/ws", "Origin: http://" + std::string(60000, 'o') + "\r\n"), {403, 431}},
      {"Host evil.example on the upgrade", upgrade(c, "/ws", "", true, true, "GET", "HTTP/1.1", "evil.example"), {403}},
      {"Host and Origin both evil.example (DNS rebinding)",
       upgrade(c, "/ws", "Origin: http://evil.example\r\n", true, true, "GET", "HTTP/1.1", "evil.example"), {403}},
      // A token in the URL means nothing (only Authorization counts): accepted unauthorised, or refused.
      {"wrong token in the URL", upgrade(c, "/ws?token=not-the-token"), {101, 401}},
      {"upgrade on another path", upgrade(c, "/other"), {404}},
      {"upgrade on an API path", upgrade(c, "/api/health"), {404}},
      {"garbage Sec-WebSocket-Extensions", upgrade(c, "/ws", "Sec-WebSocket-Extensions: permessage-deflate; client_max_window_bits=99;;\r\n"), {101, 400}},
      {"invalid UTF-8 Sec-WebSocket-Protocol", upgrade(c, "/ws", "Sec-WebSocket-Protocol: \xff\r\n"), {101, 400}},
      {"upgrade with a body", upgrade(c, "/ws", "Content-Length: 5\r\n") + "hello", {101, 400}},
      {"upgrade with a chunked body", upgrade(c, "/ws", "Transfer-Encoding: chunked\r\n") + "5\r\nhello\r\n0\r\n\r\n", {101, 400, 501}},
      {"two Sec-WebSocket-Keys", upgrade(c, "/ws", "Sec-WebSocket-Key: AQIDBAUGBwgJCgsMDQ4PEA==\r\n"), {101, 400}},
  };
}

// ---------------------------------------------------------------- WebSocket frames

struct WsCase {
  WsCase(std::string n, std::string f, std::set<int> codes, std::set<std::string> replies, bool half = false)
      : name(std::move(n)), frames(std::move(f)), close_codes(std::move(codes)), reply_types(std::move(replies)), half_close(half) {}
  std::string name;
  std::string frames;                  // sent after a successful upgrade
  std::set<int> close_codes;           // expect the server to fail the connection: allowed codes (empty: any)
  std::set<std::string> reply_types;   // or: expect a text reply of one of these types, then a working session
  bool half_close = false;             // end the stream after sending (the frame is incomplete)
};

std::vector<WsCase> ws_frame_cases() {
  auto text = [](const std::string& p) { return ws_text(p); };
  auto frame = [](FrameSpec f) { return ws_frame(f); };
  const std::set<int> protocol = {1002};
  const std::set<std::string> error = {"error"};
  std::string fragments70k;
  for (int i = 0; i < 10; ++i)
    fragments70k += ws_frame({i == 0 ? 1 : 0, std::string(7000, 'a'), i == 9});
  const std::string deep_msg = std::string(32000, '[') + std::string(32000, ']');  // 64,000 bytes: under the 64 KB limit
  const std::string deep_t = R"({"type": "ping", "t": )" + std::string(30000, '[') + std::string(30000, ']') + "}";
  const std::string deep_id = R"({"type": "ping", "id": )" + std::string(30000, '[') + std::string(30000, ']') + "}";
  const std::string deep_topics = R"({"type": "subscribe", "topics": )" + std::string(30000, '[') + std::string(30000, ']') + "}";
  return {
      {"reserved data opcode 3", frame({3, "x"}), protocol, {}},
      {"reserved control opcode 0xB", frame({0xB, "x"}), protocol, {}},
      {"unmasked client frame", frame({1, R"({"type":"ping"})", true, false}), protocol, {}},
      {"RSV1 without an extension", frame({1, R"({"type":"ping"})", true, true, 4}), protocol, {}},
      {"RSV2 set", frame({1, R"({"type":"ping"})", true, true, 2}), protocol, {}},
      {"RSV3 set", frame({1, R"({"type":"ping"})", true, true, 1}), protocol, {}},
      {"declared length 2^63-1", frame({1, "", true, true, 0, 0x7fffffffffffffffull}), {1002, 1009}, {}},
      {"declared length with the top bit set", frame({1, "", true, true, 0, 0x8000000000000001ull}), {1002, 1009}, {}},
      {"declared length 1 MB", frame({1, std::string(1000, 'a'), true, true, 0, 1u << 20}), {1009}, {}},
      {"one 70 KB message", text(std::string(70000, 'a')), {1009}, {}},
      {"70 KB message in 10 fragments", fragments70k, {1009}, {}},
      {"invalid UTF-8 text", text("\xff\xfe"), {1007}, {}},
      {"overlong UTF-8 text", text("\xc0\xaf"), {1007}, {}},
      {"UTF-8 surrogate in text", text("\xed\xa0\x80"), {1007}, {}},
      {"text ending in a truncated sequence", text("abc\xe2\x82"), {1007}, {}},
      {"invalid UTF-8 across fragments", frame({1, "a\xe2", false}) + frame({0, "\x28\xa1", true}), {1007}, {}},
      {"fragmented ping", frame({9, "p", false}), protocol, {}},
      {"fragmented close", frame({8, close_payload(1000), false}), protocol, {}},
      {"ping payload of 126 bytes", frame({9, std::string(126, 'p')}), protocol, {}},
      {"continuation without a start", frame({0, "x"}), protocol, {}},
      {"new text frame inside a fragmented message", frame({1, "{", false}) + frame({1, "}"}), protocol, {}},
      {"close with a 1-byte payload", frame({8, "\x03"}), protocol, {}},
      {"close code 999", frame({8, close_payload(999)}), protocol, {}},
      {"close code 1005 (reserved)", frame({8, close_payload(1005)}), protocol, {}},
      {"close code 1006 (reserved)", frame({8, close_payload(1006)}), protocol, {}},
      // RFC 6455 §7.4.2 defines no codes from 5000 on; Beast echoes them (Autobahn 7.13: informational).
      {"close code 5000", frame({8, close_payload(5000)}), {1002, 5000}, {}},
      {"close reason with invalid UTF-8", frame({8, close_payload(1000, "\xff\xfe")}), {1002, 1007}, {}},
      {"frame header cut short, then end of stream", std::string("\x81\xfe\x00", 3), {}, {}, true},
      {"masked payload cut short, then end of stream", frame({1, R"({"type":"ping"})"}).substr(0, 10), {}, {}, true},
      {"binary message", frame({2, "\x01\x02\x03"}), {}, error},
      {"unterminated JSON", text("{"), {}, error},
      {"JSON array", text("[1]"), {}, error},
      {"empty message", text(""), {}, error},
      {"JSON null", text("null"), {}, error},
      {"JSON string", text("\"ping\""), {}, error},
      {"type not a string", text(R"({"type": 5})"), {}, error},
      {"unknown type", text(R"({"type": "nope"})"), {}, error},
      {"subscribe without topics", text(R"({"type": "subscribe"})"), {}, error},
      {"topics not an array", text(R"({"type": "subscribe", "topics": "trial"})"), {}, error},
      {"topic not a string", text(R"({"type": "subscribe", "topics": [1]})"), {}, error},
      {"unknown non-ASCII topic", text(R"({"type": "subscribe", "topics": ["\u00ff\u0000"]})"), {}, error},
      {"rate not a number", text(R"({"type": "set_rate", "topic": "frames", "max_hz": "x"})"), {}, error},
      {"rate 1e308", text(R"({"type": "set_rate", "topic": "frames", "max_hz": 1e308})"), {}, error},
      {"rate on the trial topic", text(R"({"type": "set_rate", "topic": "trial", "max_hz": 1})"), {}, error},
      {"auth token not a string", text(R"({"type": "auth", "token": 5})"), {}, error},
      {"auth token with NUL", text(R"({"type": "auth", "token": "\u0000"})"), {}, error},
      {"control without authorization", text(R"({"type": "control", "action": "arm"})"), {}, error},
      {"number overflow", text(R"({"type": "ping", "t": 1e999})"), {}, error},
      {"trailing garbage", text(R"({"type": "ping"} x)"), {}, error},
      {"lone surrogate escape", text(R"({"type": "\ud800"})"), {}, error},
      {"deep arrays (32k levels) as the message", text(deep_msg), {}, error},
      {"deep value echoed by ping", text(deep_t), {}, error},
      {"deep id echoed in every reply", text(deep_id), {}, error},
      {"deep topics", text(deep_topics), {}, error},
  };
}

struct WsOutcome {
  std::string problem;  // "" when fine
};

// Upgrades a raw connection; returns the bytes after the 101 response (frames), or throws.
std::string raw_upgrade(RawSocket& s, const Ctx& c, Clock::time_point deadline, const std::string& target = "/ws") {
  if (!s.send(upgrade(c, target), deadline)) throw std::runtime_error("could not send the upgrade");
  if (!s.read_until(deadline, [](const std::string& r) { return r.find("\r\n\r\n") != std::string::npos; }))
    throw std::runtime_error("no upgrade response: " + printable(s.received()));
  const auto p = parse_http_responses(s.received());
  if (p.responses.empty() || p.responses[0].status != 101)
    throw std::runtime_error("upgrade refused: " + printable(s.received()));
  return s.received().substr(p.consumed);
}

// Frames the server sent after `offset` bytes of frame data, without its pings.
std::vector<ServerFrame> frames_without_pings(const std::string& data) {
  std::vector<ServerFrame> out;
  for (auto& f : parse_ws_frames(data))
    if (f.opcode != 9 && f.opcode != 10) out.push_back(std::move(f));
  return out;
}

std::string run_ws_case(const Target& t, const Ctx& c, const WsCase& k) {
  const auto deadline = Clock::now() + kHang;
  RawSocket s(t.host(), t.port());
  raw_upgrade(s, c, deadline);
  const std::size_t header_bytes = s.received().find("\r\n\r\n") + 4;
  auto frames_now = [&] { return frames_without_pings(s.received().substr(header_bytes)); };
  s.send(k.frames, deadline);  // the server may fail the connection before taking it all
  if (k.half_close) s.shutdown_write();
  if (!k.reply_types.empty()) {
    s.read_until(deadline, [&](const std::string&) {
      for (const auto& f : frames_now()) if (f.opcode == 1 || f.opcode == 8) return true;
      return false;
    });
    const auto frames = frames_now();
    if (frames.empty()) return s.eof() ? "closed the connection instead of replying" : "hang: no reply within 5 s";
    if (frames[0].opcode == 8) return "closed (code " + std::to_string(frames[0].close_code()) + ") instead of replying";
    const auto reply = json::parse(frames[0].payload, nullptr, false);
    if (reply.is_discarded()) return "reply is not JSON: " + printable(frames[0].payload);
    const std::string type = reply.value("type", "");
    if (!k.reply_types.count(type)) return "reply of type '" + type + "': " + printable(frames[0].payload);
    // The session still works.
    const std::size_t before = frames.size();
    s.send(ws_text(R"({"type": "ping", "t": 42})"), deadline);
    s.read_until(deadline, [&](const std::string&) { return frames_now().size() > before; });
    const auto after = frames_now();
    if (after.size() <= before) return "no pong after the error reply";
    const auto pong = json::parse(after[before].payload, nullptr, false);
    if (pong.is_discarded() || pong.value("type", "") != "pong") return "expected a pong, got " + printable(after[before].payload);
    return "";
  }
  // The server must fail the connection: a close frame (with an allowed code) or the end of the
  // TCP stream, within the hang limit.
  s.read_until(deadline, [&](const std::string&) {
    for (const auto& f : frames_now()) if (f.opcode == 8) return true;
    return false;
  });
  const auto frames = frames_now();
  for (const auto& f : frames) {
    if (f.opcode == 8) {
      const int code = f.close_code();
      if (code == 1011) return "closed with 1011 (internal error)";
      if (!k.close_codes.empty() && !k.close_codes.count(code)) {
        std::string want;
        for (int x : k.close_codes) want += (want.empty() ? "" : "/") + std::to_string(x);
        return "closed with code " + std::to_string(code) + ", expected " + want;
      }
      return "";
    }
    if (f.opcode == 1) {
      // Text before the close (e.g. an error reply) is acceptable; keep looking for the close.
      continue;
    }
  }
  if (s.eof()) return "";  // failed the TCP connection without a close frame: allowed by RFC 6455 §7.1.7
  return "hang: neither a close frame nor the end of the connection within 5 s";
}

// ---------------------------------------------------------------- WAV uploads

std::string le16(unsigned v) { return {static_cast<char>(v & 0xff), static_cast<char>((v >> 8) & 0xff)}; }
std::string le32(std::uint32_t v) {
  return {static_cast<char>(v & 0xff), static_cast<char>((v >> 8) & 0xff), static_cast<char>((v >> 16) & 0xff),
          static_cast<char>((v >> 24) & 0xff)};
}

struct WavSpec {
  unsigned format = 1, channels = 1, bits = 16;
  std::uint32_t rate = 16000;
  std::optional<std::uint32_t> byte_rate, riff_size, fmt_size, data_size;
  std::optional<unsigned> block_align;
  std::size_t samples = 8000;  // bytes of data = samples * channels * bits / 8 (at least 1)
  bool data_chunk = true;
};

std::string wav(const WavSpec& w) {
  const unsigned ba = w.block_align.value_or(w.channels * w.bits / 8);
  std::size_t data_bytes = w.samples * std::max(1u, w.channels) * std::max(8u, w.bits) / 8;
  if (data_bytes > (1u << 20)) data_bytes = 1u << 20;
  std::string data;
  data.reserve(data_bytes);
  for (std::size_t i = 0; i < data_bytes; ++i) data.push_back(static_cast<char>((i * 37) & 0xff));
  std::string fmt = le16(w.format) + le16(w.channels) + le32(w.rate) + le32(w.byte_rate.value_or(w.rate * ba)) + le16(ba) + le16(w.bits);
  std::string body = "WAVE";
  body += "fmt " + le32(w.fmt_size.value_or(static_cast<std::uint32_t>(fmt.size()))) + fmt;
  if (w.data_chunk) body += "data" + le32(w.data_size.value_or(static_cast<std::uint32_t>(data.size()))) + data;
  return "RIFF" + le32(w.riff_size.value_or(static_cast<std::uint32_t>(body.size()))) + body;
}

std::vector<std::pair<std::string, std::string>> bad_wavs() {
  auto w = [](auto f) {
    WavSpec s;
    f(s);
    return wav(s);
  };
  return {
      {"zero channels", w([](WavSpec& s) { s.channels = 0; })},
      {"65535 channels", w([](WavSpec& s) { s.channels = 65535; s.samples = 4; })},
      {"sample rate 0", w([](WavSpec& s) { s.rate = 0; })},
      {"sample rate 1 Hz", w([](WavSpec& s) { s.rate = 1; })},
      {"sample rate 4294967295", w([](WavSpec& s) { s.rate = 0xffffffffu; })},
      {"sample rate 100 MHz", w([](WavSpec& s) { s.rate = 100000000; })},
      {"MP3-in-WAV format tag", w([](WavSpec& s) { s.format = 0x55; })},
      {"unknown format tag 0x1234", w([](WavSpec& s) { s.format = 0x1234; })},
      {"zero bits per sample", w([](WavSpec& s) { s.bits = 0; })},
      {"float format with 16 bits", w([](WavSpec& s) { s.format = 3; })},
      {"data chunk size larger than the file", w([](WavSpec& s) { s.data_size = 0x7fffffffu; })},
      {"data chunk claiming an hour of audio", w([](WavSpec& s) { s.data_size = 16000u * 2u * 3600u; s.samples = 800; })},
      {"fmt chunk size 4 GiB", w([](WavSpec& s) { s.fmt_size = 0xfffffff0u; })},
      {"zero block align", w([](WavSpec& s) { s.block_align = 0; })},
      {"block align disagrees with channels", w([](WavSpec& s) { s.block_align = 7; })},
      {"no data chunk", w([](WavSpec& s) { s.data_chunk = false; })},
      {"header only", wav(WavSpec{}).substr(0, 44)},
      {"RIFF then garbage", "RIFF" + std::string(200, '\xee')},
  };
}

// ---------------------------------------------------------------- the tests

Ctx ctx_of(const Target& t) { return Ctx{t.authority(), t.token()}; }

void expect_no_crash(const BatchResult& b) { EXPECT_EQ(b.crashes, 0) << "requests crashed the server"; }

TEST(Robustness, MalformedRequestLinesGetJson4xxAndTheServerStaysUp) {
  Target t("robust-request-line", false);
  expect_no_crash(run_batch(t, "request line", request_line_cases(ctx_of(t))));
}

TEST(Robustness, MalformedHeadersGetJson4xxAndTheServerStaysUp) {
  Target t("robust-headers", false);
  expect_no_crash(run_batch(t, "headers", header_cases(ctx_of(t))));
}

TEST(Robustness, BadContentLengthChunkedAndTransferEncodingGetJson4xxOr501) {
  Target t("robust-framing", false);
  expect_no_crash(run_batch(t, "content-length/chunked", framing_cases(ctx_of(t))));
}

TEST(Robustness, MalformedAndDeeplyNestedJsonBodiesGet400) {
  Target t("robust-json", false);
  expect_no_crash(run_batch(t, "JSON", json_cases(ctx_of(t))));
  // Within the depth limit, nesting is fine.
  HttpClient c(t.host(), t.port());
  json nested = 1;
  for (int i = 0; i < 20; ++i) nested = json{{"a", nested}};
  auto ok = c.post_json("/api/sessions", {{"participant", "P-nested"}, {"metadata", nested}}, t.token());
  EXPECT_EQ(ok.status, 201) << ok.body;
}

TEST(Robustness, InvalidUtf8FromTheClientNeverBreaksAJsonErrorBody) {
  Target t("robust-utf8", false);
  expect_no_crash(run_batch(t, "invalid UTF-8", utf8_cases(ctx_of(t))));
}

TEST(Robustness, PathTraversalNeverLeavesTheWebRootOrTheStore) {
  Target t("robust-traversal", false);
  expect_no_crash(run_batch(t, "traversal", traversal_cases(ctx_of(t), t.token())));
}

TEST(Robustness, BadRangesGet416WithJsonAndContentRange) {
  Target t("robust-range", false);
  expect_no_crash(run_batch(t, "Range", range_cases(ctx_of(t))));
  // A good range still works.
  HttpClient c(t.host(), t.port());
  auto r = c.get("/assets/clip.bin", {{"Range", "bytes=10-19"}});
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.body, std::string(10, 'v'));
}

TEST(Robustness, MalformedQueryStringsGet400) {
  Target t("robust-query", false);
  expect_no_crash(run_batch(t, "query", query_cases(ctx_of(t))));
}

TEST(Robustness, ForeignHostsGet403AndATokenInTheUrlDoesNotAuthorize) {
  Target t("robust-host", false);
  expect_no_crash(run_batch(t, "Host allowlist / token", host_and_token_cases(ctx_of(t))));
  // The names a local browser uses are allowed, and the token in Authorization works.
  for (const std::string& host : {std::string("localhost"), std::string("127.0.0.1"), t.authority(),
                                 "localhost:" + std::to_string(t.port())}) {
    const auto r = raw_exchange(t.host(), t.port(), "GET /api/health HTTP/1.1\r\nHost: " + host + "\r\n\r\n");
    const auto p = parse_http_responses(r.bytes);
    ASSERT_FALSE(p.responses.empty()) << host;
    EXPECT_EQ(p.responses[0].status, 200) << "Host: " << host << " -> " << p.responses[0].body;
  }
  HttpClient c(t.host(), t.port());
  EXPECT_EQ(c.post_json("/api/sessions", {{"participant", "P-bearer"}}, t.token()).status, 201);
  // A token in the /ws URL does not authorize control messages.
  try {
    WsClient ws(t.host(), t.port(), "/ws?token=" + t.token());
    ws.send_json({{"type", "control"}, {"action", "arm"}});
    auto e = ws.read_type("error", 5s);
    ASSERT_TRUE(e) << "no error reply to a control message on a /ws?token= connection";
    EXPECT_EQ((*e)["detail"]["status"], 401) << e->dump();
  } catch (const std::runtime_error& e) {
    // Refusing the upgrade outright is also fine, as long as it is a 4xx.
    SUCCEED() << e.what();
  }
  std::string why;
  EXPECT_TRUE(t.healthy(&why)) << why;
}

TEST(Robustness, BadWebSocketUpgradesGetJson4xx) {
  Target t("robust-ws-upgrade", false);
  expect_no_crash(run_batch(t, "WebSocket upgrade", ws_upgrade_cases(ctx_of(t))));
}

TEST(Robustness, BadWebSocketFramesFailTheConnectionAndBadMessagesGetErrorReplies) {
  Target t("robust-ws-frames", false);
  const Ctx c = ctx_of(t);
  BatchResult b;
  for (const auto& k : ws_frame_cases()) {
    ++b.requests;
    std::string problem;
    try {
      problem = run_ws_case(t, c, k);
    } catch (const std::exception& e) {
      problem = std::string("client error: ") + e.what();
    }
    std::string why;
    if (!t.healthy(&why)) {
      ++b.crashes;
      const std::string err = t.restart();
      problem += (problem.empty() ? "" : "; ") + std::string("the server stopped answering /api/health (") + why +
                 "); its stderr:\n" + err;
    }
    if (!problem.empty()) {
      ++b.failures;
      ADD_FAILURE() << "[WebSocket frames] " << k.name << ": " << problem << "\n    frames: " << printable(k.frames, 120);
    }
  }
  std::cout << "[ batch    ] WebSocket frames: " << b.requests << " malformed frames/messages, " << b.failures
            << " failed, " << b.crashes << " crashed the server\n";
  std::string why;
  EXPECT_TRUE(t.healthy(&why)) << why;
  expect_no_crash(b);
}

// Needs the fear module (models, the simulated robot): an upload is decoded only by it.
TEST(Robustness, WavUploadsWithBadHeadersGet400AndStoreNoTrial) {
  const auto cfg = config::load_config(config::default_config_path());
  STARTLE_REQUIRE_PATH(cfg.at("sound.model").get<std::string>());
  STARTLE_REQUIRE_PATH(cfg.at("motion.models_dir").get<std::string>());
  Target t("robust-wav", true);
  HttpClient c(t.host(), t.port());
  if (c.get("/api/health").json().value("controller", false) != true) GTEST_SKIP() << "the fear module did not start here";
  const Ctx x = ctx_of(t);
  std::vector<Case> cases;
  for (const auto& [name, bytes] : bad_wavs()) {
    cases.push_back({name + " (raw body)",
                     req(x, "POST", "/api/trigger?azimuth_deg=10", x.bearer() + "Content-Type: audio/wav\r\n", bytes), {400}});
    MultipartBuilder m;
    m.file("sound", "bad.wav", "audio/wav", bytes).field("azimuth_deg", "10");
    const auto [body, type] = m.finish();
    cases.push_back({name + " (multipart)", req(x, "POST", "/api/trigger", x.bearer() + "Content-Type: " + type + "\r\n", body), {400}});
  }
  const auto b = run_batch(t, "WAV uploads", cases);
  expect_no_crash(b);
  // Nothing was started or stored.
  auto trials = c.get("/api/trials").json();
  EXPECT_EQ(trials.value("total", trials["trials"].size()), 0u) << trials.dump().substr(0, 500);
  EXPECT_EQ(c.get("/api/state").json()["controller"]["trial"], nullptr);
  // A RIFF size of 0xFFFFFFFF is what streaming writers put there ("unknown length"); with a
  // consistent fmt and data chunk it may be accepted, or refused, but never a 5xx.
  WavSpec streamed;
  streamed.riff_size = 0xffffffffu;
  auto r = c.request(beast::http::verb::post, "/api/trigger?azimuth_deg=10", wav(streamed), "audio/wav", HttpClient::auth(t.token()));
  EXPECT_TRUE(r.status == 202 || r.status == 400) << r.status << " " << r.body;
  if (r.status == 202) {
    c.request(beast::http::verb::post, "/api/control/stop", "", "", HttpClient::auth(t.token()));
    for (int i = 0; i < 200 && c.get("/api/state").json()["controller"]["trial"] != nullptr; ++i) std::this_thread::sleep_for(50ms);
  }
  std::string why;
  EXPECT_TRUE(t.healthy(&why)) << why;
}

TEST(Robustness, TheSuiteSendsAtLeast80MalformedRequests) {
  const Ctx c;
  const std::size_t n = request_line_cases(c).size() + header_cases(c).size() + framing_cases(c).size() +
                        json_cases(c).size() + utf8_cases(c).size() + traversal_cases(c, c.token).size() +
                        range_cases(c).size() + query_cases(c).size() + host_and_token_cases(c).size() +
                        ws_upgrade_cases(c).size() + ws_frame_cases().size() + 2 * bad_wavs().size();
  std::cout << "[ count    ] " << n << " malformed requests in the robustness suite\n";
  EXPECT_GE(n, 80u);
}

}  // namespace
}  // namespace startle::test
