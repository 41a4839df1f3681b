// The OpenAPI document and the router agree both ways: every documented operation is a real
// route and every route is documented.
#include <gtest/gtest.h>

#include <set>

#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {

std::string verb_name(server::http::verb v) {
  std::string s(server::http::to_string(v));
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

TEST(OpenApi, DocumentAndRouterListTheSameOperations) {
  ServerFixture f("openapi");
  const auto doc = server::load_openapi(source_dir() / "server" / "openapi.json");
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  std::set<std::string> documented, routed;
  static const std::set<std::string> methods = {"get", "put", "post", "delete", "patch", "head", "options"};
  for (auto it = doc["paths"].begin(); it != doc["paths"].end(); ++it)
    for (auto op = it.value().begin(); op != it.value().end(); ++op)
      if (methods.count(op.key())) documented.insert(op.key() + " " + it.key());
  for (const auto& r : f.app->router().routes()) routed.insert(verb_name(r.method) + " " + r.pattern);
  for (const auto& d : documented) EXPECT_TRUE(routed.count(d)) << "documented but not routed: " << d;
  for (const auto& r : routed) EXPECT_TRUE(documented.count(r)) << "routed but not documented: " << r;
  EXPECT_GE(routed.size(), 30u);
}

TEST(OpenApi, EveryOperationHasAnErrorResponseAndPathParametersAreDeclared) {
  const auto doc = server::load_openapi(source_dir() / "server" / "openapi.json");
  for (auto it = doc["paths"].begin(); it != doc["paths"].end(); ++it) {
    const std::string path = it.key();
    std::size_t captures = 0;
    for (char c : path) captures += c == '{';
    for (auto op = it.value().begin(); op != it.value().end(); ++op) {
      EXPECT_TRUE(op.value().contains("responses") && op.value()["responses"].contains("default")) << path;
      std::size_t declared = 0;
      for (const auto& p : op.value().value("parameters", nlohmann::json::array())) {
        const std::string ref = p.value("$ref", "");
        const auto& def = ref.empty() ? p : doc["components"]["parameters"][ref.substr(ref.rfind('/') + 1)];
        if (def.value("in", "") == "path") ++declared;
      }
      EXPECT_EQ(declared, captures) << op.key() << " " << path;
    }
  }
}

TEST(OpenApi, ServedDocumentIsTheCheckedInOne) {
  ServerFixture f("openapi-served");
  auto r = f.http->get("/api/openapi.json");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.json(), server::load_openapi(source_dir() / "server" / "openapi.json"));
}

}  // namespace
}  // namespace startle::test
