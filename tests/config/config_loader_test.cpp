#include "core/config/config_loader.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/config/config_error.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace fs = std::filesystem;
using startle::config::ConfigError;
using startle::config::load_config;
using nlohmann::json;

namespace {

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// Asserts that loading throws a ConfigError whose message contains every fragment.
void expect_error(const fs::path& file, const std::vector<std::string>& fragments,
                  const std::vector<std::string>& overrides = {}) {
  try {
    load_config(file, overrides);
    FAIL() << "expected a ConfigError for " << file;
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "error must be one line: " << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

}  // namespace

TEST(ConfigLoader, ShippedDefaultIsValidAndFilled) {
  auto cfg = load_config(startle::config::default_config_path());
  EXPECT_EQ(cfg.at("server.port").get<int>(), 8080);
  EXPECT_EQ(cfg.at("server.bind").get<std::string>(), "127.0.0.1");
  EXPECT_EQ(cfg.at("robot.kind").get<std::string>(), "sim");
  EXPECT_TRUE(fs::path(cfg.at("server.web_root").get<std::string>()).is_absolute());
}

TEST(ConfigLoader, PathsResolveRelativeToTheConfigFile) {
  auto dir = startle::test::scratch_dir("config-paths");
  fs::create_directories(dir / "sub");
  auto file = write_file(dir / "sub", "c.json", R"({"server": {"web_root": "site", "data_dir": "/abs/data"}})");
  auto cfg = load_config(file);
  EXPECT_EQ(fs::path(cfg.at("server.web_root").get<std::string>()), fs::absolute(dir / "sub" / "site"));
  EXPECT_EQ(cfg.at("server.data_dir").get<std::string>(), "/abs/data");
}

TEST(ConfigLoader, WrongEnumNamesFilePathAndReason) {
  auto dir = startle::test::scratch_dir("config-enum");
  auto file = write_file(dir, "bad.json", R"({"robot": {"kind": "nao"}})");
  expect_error(file, {file.string() + ": robot.kind: expected one of \"sim\", \"naoqi\", got \"nao\""});
}

TEST(ConfigLoader, UnknownKeysAreErrors) {
  auto dir = startle::test::scratch_dir("config-unknown");
  expect_error(write_file(dir, "a.json", R"({"server": {"prot": 80}})"), {"server.prot", "unknown key"});
  expect_error(write_file(dir, "b.json", R"({"srever": {}})"), {"srever", "unknown key"});
}

TEST(ConfigLoader, WrongTypesAndRanges) {
  auto dir = startle::test::scratch_dir("config-types");
  expect_error(write_file(dir, "a.json", R"({"server": {"port": "80"}})"), {"server.port", "expected integer, got string"});
  expect_error(write_file(dir, "b.json", R"({"server": {"port": 99999}})"), {"server.port", "<= 65535"});
  expect_error(write_file(dir, "c.json", R"({"server": {"port": 8.5}})"), {"server.port", "expected integer"});
  expect_error(write_file(dir, "d.json", R"([1, 2])"), {"top level"});
  expect_error(write_file(dir, "e.json", R"({"server": {"allowed_origins": [1]}})"), {"server.allowed_origins[0]"});
}

TEST(ConfigLoader, MalformedJsonGivesLineAndColumn) {
  auto dir = startle::test::scratch_dir("config-malformed");
  expect_error(write_file(dir, "a.json", "{\n  \"server\": {\"port\": 80,}\n}"), {"a.json", "invalid JSON at line 2"});
  expect_error(write_file(dir, "empty.json", ""), {"invalid JSON"});
  expect_error(dir / "missing.json", {"missing.json", "cannot open"});
}

TEST(ConfigLoader, CliOverrides) {
  auto file = startle::config::default_config_path();
  auto cfg = load_config(file, {"server.port=9001", "robot.kind=naoqi", "log.level=debug"});
  EXPECT_EQ(cfg.at("server.port").get<int>(), 9001);
  EXPECT_EQ(cfg.at("robot.kind").get<std::string>(), "naoqi");
  expect_error(file, {"robot.kind", "expected one of"}, {"robot.kind=nao"});
  expect_error(file, {"--set", "KEY.PATH=VALUE"}, {"server.port"});
  expect_error(file, {"server.nope", "unknown key"}, {"server.nope=1"});
}

TEST(Cli, HelpListsCommands) {
  auto r = startle::test::run_startle({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("serve"), std::string::npos) << r.out;
}

TEST(Cli, BadConfigIsOneLineAndExitCode2) {
  auto dir = startle::test::scratch_dir("cli-bad-config");
  auto file = write_file(dir, "bad.json", R"({"robot": {"kind": "nao"}})");
  auto r = startle::test::run_startle({"serve", "--config", file.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "startle: " + file.string() + ": robot.kind: expected one of \"sim\", \"naoqi\", got \"nao\"\n");
}

TEST(Cli, PortOutOfRangeIsRejected) {
  auto r = startle::test::run_startle({"serve", "--port", "99999"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--port"), std::string::npos) << r.err;
}
