// Everything a server writes lives under server.data_dir unless the config names another place:
// the captured clips and the simulated robot's speech default to <data_dir>/clips and
// <data_dir>/speech; explicit settings (also "", not written) are kept.
#include <gtest/gtest.h>

#include "core/config/config_loader.hpp"
#include "tests/support/test_env.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
namespace fs = std::filesystem;

TEST(DataDir, ClipsAndSpeechDefaultUnderTheDataDir) {
  const auto dir = scratch_dir("data-dir-defaults");
  const auto cfg = config::validate_config({{"server", {{"data_dir", "site/data"}}}}, "test", dir);
  const fs::path data = cfg.at("server.data_dir").get<std::string>();
  EXPECT_EQ(data, dir / "site/data");
  EXPECT_EQ(fs::path(cfg.at("pipeline.clip_dir").get<std::string>()), data / "clips");
  EXPECT_EQ(fs::path(cfg.at("sim.speech_dir").get<std::string>()), data / "speech");

  // Two servers with their own data dirs share nothing.
  const auto other = config::validate_config({{"server", {{"data_dir", "other"}}}}, "test", dir);
  EXPECT_NE(other.at("pipeline.clip_dir"), cfg.at("pipeline.clip_dir"));
  EXPECT_NE(other.at("sim.speech_dir"), cfg.at("sim.speech_dir"));
}

TEST(DataDir, ExplicitPathsAreKept) {
  const auto dir = scratch_dir("data-dir-explicit");
  const auto cfg = config::validate_config(
      {{"server", {{"data_dir", "data"}}}, {"pipeline", {{"clip_dir", "elsewhere/clips"}}}, {"sim", {{"speech_dir", "/tmp/voices"}}}},
      "test", dir);
  EXPECT_EQ(fs::path(cfg.at("pipeline.clip_dir").get<std::string>()), dir / "elsewhere/clips");
  EXPECT_EQ(fs::path(cfg.at("sim.speech_dir").get<std::string>()), fs::path("/tmp/voices"));
}

TEST(DataDir, TheShippedConfigWithADataDirOverride) {
  const auto dir = scratch_dir("data-dir-override");
  const auto cfg = config::load_config(config::default_config_path(), {"server.data_dir=" + (dir / "d").string()});
  EXPECT_EQ(fs::path(cfg.at("pipeline.clip_dir").get<std::string>()), dir / "d" / "clips");
  EXPECT_EQ(fs::path(cfg.at("sim.speech_dir").get<std::string>()), dir / "d" / "speech");
}

}  // namespace
}  // namespace startle::test
