// The detector config section: defaults from config/schema/detector.schema.json resolve to the
// shipped detector (NanoDet with the door/window head), and bad values are rejected.
#include <gtest/gtest.h>

#include "core/config/config_error.hpp"
#include "core/config/config_loader.hpp"
#include "tests/support/test_env.hpp"

namespace fs = std::filesystem;

TEST(DetectorConfig, DefaultsPointAtTheShippedSidecar) {
  const auto cfg = startle::config::load_config(startle::test::source_dir() / "config" / "default.json", {},
                                                startle::test::source_dir() / "config" / "schema");
  const fs::path model = cfg.at("detector.model").get<std::string>();
  EXPECT_EQ(fs::weakly_canonical(model), fs::weakly_canonical(startle::test::source_dir() / "models/detector/nanodet_doorwin/nanodet_doorwin.json"));
  EXPECT_DOUBLE_EQ(cfg.at("detector.merge_tolerance_deg").get<double>(), 8);
  EXPECT_THROW(startle::config::load_config(startle::test::source_dir() / "config" / "default.json",
                                            {"detector.merge_tolerance_deg=120"}, startle::test::source_dir() / "config" / "schema"),
               startle::config::ConfigError);
}
