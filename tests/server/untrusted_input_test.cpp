// The pieces that make untrusted bytes safe before they reach nlohmann or a client: the JSON
// depth check (against nlohmann's own depth of the parsed document), printable() (its output
// always serialises strictly), the Host allowlist, and the router's guard (any exception from a
// handler becomes a JSON error whose body parses).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "core/util/json_limits.hpp"
#include "server/http/host_allowlist.hpp"
#include "server/http/router.hpp"
#include "server/http/ws_handshake.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using server::HostAllowlist;

// Depth of a parsed document, by recursion: the independent reference for the text scanner.
std::size_t reference_depth(const json& j) {
  if (!j.is_structured()) return 0;
  std::size_t deepest = 0;
  for (const auto& v : j) deepest = std::max(deepest, reference_depth(v));
  return deepest + 1;
}

json random_document(std::mt19937& rng, int depth_left) {
  std::uniform_int_distribution<int> kind(0, 5);
  const int k = depth_left <= 0 ? 3 + kind(rng) % 3 : kind(rng);
  if (k == 0 || k == 1) {
    json a = json::array();
    for (int i = rng() % 4; i > 0; --i) a.push_back(random_document(rng, depth_left - 1));
    return a;
  }
  if (k == 2) {
    json o = json::object();
    // Keys with brackets, quotes and escapes: the scanner must not count what is inside strings.
    for (int i = rng() % 4; i > 0; --i) o["k[{\"\\" + std::to_string(rng() % 100)] = random_document(rng, depth_left - 1);
    return o;
  }
  if (k == 3) return std::string("s]}\\\"[{") + std::to_string(rng() % 10);
  if (k == 4) return static_cast<int>(rng() % 1000);
  return nullptr;
}

TEST(JsonLimits, TextDepthEqualsTheParsedDocumentsDepth) {
  std::mt19937 rng(7);
  for (int i = 0; i < 500; ++i) {
    const json doc = random_document(rng, 1 + static_cast<int>(rng() % 12));
    const std::string text = doc.dump(static_cast<int>(rng() % 2) - 1);
    EXPECT_EQ(util::json_nesting_depth(text, 1000), reference_depth(doc)) << text;
  }
}

TEST(JsonLimits, DeepDocumentsAreRefusedBeforeParsing) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const auto r = util::parse_json_limited(deep);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.too_deep);
  EXPECT_NE(r.error.find("deeper than 64"), std::string::npos);
  EXPECT_EQ(util::json_nesting_depth(deep, 64), 65u);  // counting stops just past the limit
  const std::string ok = std::string(64, '[') + std::string(64, ']');
  EXPECT_TRUE(util::parse_json_limited(ok).ok());
  EXPECT_FALSE(util::parse_json_limited(std::string(65, '[') + std::string(65, ']')).ok());
}

TEST(JsonLimits, ParseErrorsAreSafeToSerialise) {
  const auto r = util::parse_json_limited("{\"a\": \xff\xfe}");
  ASSERT_FALSE(r.ok());
  EXPECT_FALSE(r.too_deep);
  EXPECT_NO_THROW((void)json(r.error).dump());  // strict dump: throws on invalid UTF-8
  EXPECT_NE(r.error.find("\\xFF"), std::string::npos) << r.error;
}

TEST(JsonLimits, PrintableKeepsValidUtf8AndEscapesTheRest) {
  EXPECT_EQ(util::printable("héllo ✓ 😀"), "héllo ✓ 😀");
  EXPECT_EQ(util::printable("a\xff" "b"), "a\\xFFb");
  EXPECT_EQ(util::printable("\xc3"), "\\xC3");                  // truncated sequence
  EXPECT_EQ(util::printable("\xed\xa0\x80"), "\\xED\\xA0\\x80");  // UTF-16 surrogate
  EXPECT_EQ(util::printable("\xc0\xaf"), "\\xC0\\xAF");          // overlong '/'
  EXPECT_EQ(util::printable("line\nbreak"), "line\\x0Abreak");
  EXPECT_EQ(util::printable(std::string(500, 'x'), 10), std::string(10, 'x') + "…");
  std::mt19937 rng(3);
  for (int i = 0; i < 2000; ++i) {
    std::string bytes(rng() % 40, '\0');
    for (auto& c : bytes) c = static_cast<char>(rng());
    EXPECT_NO_THROW((void)json(util::printable(bytes)).dump());
    EXPECT_NO_THROW((void)util::printable_json(json{{bytes, bytes}}).dump());
  }
}

TEST(HostAllowlist, LocalNamesIpLiteralsAndConfiguredNamesOnly) {
  const HostAllowlist hosts("127.0.0.1", {"robot-lab.local", "Dash.Example:8443"});
  for (const char* ok : {"localhost", "LOCALHOST:8080", "localhost.", "127.0.0.1", "127.0.0.1:8080", "[::1]:8080",
                         "192.168.1.20:80", "robot-lab.local", "robot-lab.local:8080", "dash.example"})
    EXPECT_TRUE(hosts.allows(ok)) << ok;
  for (const char* bad : {"evil.example", "evil.example:8080", "localhost.evil.example", "", "[::1", "a:b:c",
                          "exa mple", "robot-lab.local.evil", "\xff",
                          // what follows the name must be ":digits" (a proxy may read these as evil.example)
                          "127.0.0.1:1@evil.example", "localhost:80 evil.example", "[::1]x", "[::1]:8o", "localhost:1234567"})
    EXPECT_FALSE(hosts.allows(bad)) << bad;
  EXPECT_TRUE(HostAllowlist("0.0.0.0", {"*"}).allows("anything.example"));
  EXPECT_EQ(HostAllowlist::host_name("[FE80::1]:80"), "fe80::1");
}

TEST(WebSocketHandshake, KeyMustBeSixteenBytesInBase64) {
  EXPECT_TRUE(server::is_valid_websocket_key("dGhlIHNhbXBsZSBub25jZQ=="));  // RFC 6455's example
  EXPECT_TRUE(server::is_valid_websocket_key("AQIDBAUGBwgJCgsMDQ4PEA=="));  // bytes 1..16
  // A slow reference: decode with a table, re-encode, and accept only 16 bytes that round-trip.
  const std::string chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  auto reference_valid = [&](const std::string& k) {
    if (k.size() % 4 != 0) return false;
    std::vector<unsigned char> bytes;
    for (std::size_t g = 0; g < k.size(); g += 4) {
      unsigned value = 0;
      int pad = 0;
      for (std::size_t i = 0; i < 4; ++i) {
        const char ch = k[g + i];
        if (ch == '=') { ++pad; value <<= 6; continue; }
        const auto at = chars.find(ch);
        if (pad || at == std::string::npos) return false;
        value = (value << 6) | static_cast<unsigned>(at);
      }
      if (pad > 2 || (pad && g + 4 != k.size())) return false;
      for (int b = 0; b < 3 - pad; ++b) bytes.push_back(static_cast<unsigned char>(value >> (16 - 8 * b)));
    }
    std::string again;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
      const unsigned v = (bytes[i] << 16) | ((i + 1 < bytes.size() ? bytes[i + 1] : 0) << 8) | (i + 2 < bytes.size() ? bytes[i + 2] : 0);
      const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
      for (std::size_t c = 0; c < 4; ++c) again += c <= n ? chars[(v >> (18 - 6 * c)) & 63] : '=';
    }
    return bytes.size() == 16 && again == k;
  };
  std::mt19937 rng(7);
  int valid = 0;
  for (int i = 0; i < 2000; ++i) {
    std::string k(22, 'A');
    for (auto& ch : k) ch = chars[rng() % chars.size()];
    k += "==";
    valid += reference_valid(k);
    EXPECT_EQ(server::is_valid_websocket_key(k), reference_valid(k)) << k;
  }
  EXPECT_GT(valid, 50);   // both kinds were drawn: 1 in 16 random keys is canonical
  EXPECT_LT(valid, 300);
  for (const char* bad : {"", "abc", "dGhlIHNhbXBsZSBub25jZQ", "dGhlIHNhbXBsZSBub25jZQ=", "dGhlIHNhbXBsZSBub25jZQ==x",
                          "dGhlIHNhbXBsZSBub25jZ\xff==", "dGhlIHNhbXBsZSBub25j====", "dGhlIHNhbXBsZSBub25jZQ=="
                          "dGhlIHNhbXBsZSBub25jZQ=="})
    EXPECT_FALSE(server::is_valid_websocket_key(bad)) << bad;
}

TEST(WebSocketHandshake, BadHandshakesGetJsonRefusals) {
  auto upgrade = [](unsigned version) {
    server::Request req{server::http::verb::get, "/ws", version};
    req.set(server::http::field::host, "localhost");
    req.set(server::http::field::connection, "Upgrade");
    req.set(server::http::field::upgrade, "websocket");
    req.set(server::http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
    req.set(server::http::field::sec_websocket_version, "13");
    return req;
  };
  EXPECT_FALSE(server::check_websocket_handshake(upgrade(11)));
  auto status_of = [](const server::Request& req) { return static_cast<int>(server::check_websocket_handshake(req)->result()); };
  EXPECT_EQ(status_of(upgrade(10)), 400);
  auto no_key = upgrade(11);
  no_key.erase(server::http::field::sec_websocket_key);
  EXPECT_EQ(status_of(no_key), 400);
  auto two_keys = upgrade(11);
  two_keys.insert(server::http::field::sec_websocket_key, "AQIDBAUGBwgJCgsMDQ4PEA==");
  EXPECT_EQ(status_of(two_keys), 400);
  auto short_key = upgrade(11);
  short_key.set(server::http::field::sec_websocket_key, "abc");
  EXPECT_EQ(status_of(short_key), 400);
  auto old_version = upgrade(11);
  old_version.set(server::http::field::sec_websocket_version, "8");
  const auto refusal = server::check_websocket_handshake(old_version);
  ASSERT_TRUE(refusal);
  EXPECT_EQ(static_cast<int>(refusal->result()), 426);
  EXPECT_EQ((*refusal)[server::http::field::sec_websocket_version], "13");  // what we speak (RFC 6455 §4.4)
  EXPECT_TRUE(nlohmann::json::parse(refusal->body()).contains("error"));
}

server::Request get(const std::string& target) {
  server::Request req{server::http::verb::get, target, 11};
  return req;
}

TEST(RouterGuard, EveryExceptionBecomesAJsonErrorThatParses) {
  server::Router r;
  r.add(server::http::verb::get, "/api/things/{id}", [](const server::Request&, const server::RouteMatch& m) -> server::Response {
    // Echoes the raw (percent-decoded) id, as a "no such thing" handler does.
    throw server::HttpError(server::http::status::not_found, "no thing " + m.params.at("id"), {{"id", m.params.at("id")}});
  });
  r.add(server::http::verb::get, "/api/int", [](const server::Request&, const server::RouteMatch&) -> server::Response {
    throw 42;
  });
  r.add(server::http::verb::get, "/api/type", [](const server::Request&, const server::RouteMatch&) -> server::Response {
    (void)json("x").get<int>();  // nlohmann type_error
    return {};
  });
  const auto not_found = r.dispatch(get("/api/things/%FF%C3"));
  EXPECT_EQ(not_found.result(), server::http::status::not_found);
  const json body = json::parse(not_found.body());  // throws if the body is not valid JSON/UTF-8
  EXPECT_EQ(body["detail"]["id"], "\\xFF\\xC3");
  EXPECT_EQ(r.dispatch(get("/api/int")).result(), server::http::status::internal_server_error);
  EXPECT_TRUE(json::parse(r.dispatch(get("/api/int")).body()).contains("error"));
  EXPECT_EQ(r.dispatch(get("/api/type")).result(), server::http::status::bad_request);
  const auto unknown = r.dispatch(get("/api/\xff\xfe"));
  EXPECT_EQ(unknown.result(), server::http::status::not_found);
  EXPECT_TRUE(json::accept(unknown.body())) << unknown.body();
}

}  // namespace
}  // namespace startle::test
