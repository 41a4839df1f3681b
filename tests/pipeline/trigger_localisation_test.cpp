// Short sounds through the operator's trigger path (`startle eval trigger`: decoded like an upload,
// played into the simulated room, heard by the configured watcher), one after another, so that
// every trigger after the first finds the head still turned from the previous trial. The robot
// must localise them in the room, not relative to wherever its head points.
#include <gtest/gtest.h>

#include "core/config/config_loader.hpp"
#include "tests/support/shipped_detector.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

TEST(TriggerLocalisation, ShortClipsAfterEarlierTurnsAreLocalisedInTheRoom) {
  const auto sounds = startle::test::data_dir() / "sounds";
  STARTLE_REQUIRE_PATH(sounds / "metadata.csv");
  const auto cfg = startle::config::load_config(startle::config::default_config_path());
  STARTLE_REQUIRE_PATH(cfg.at("sound.model").get<std::string>());
  STARTLE_REQUIRE_PATH(cfg.at("motion.models_dir").get<std::string>());
  STARTLE_REQUIRE_PATH(startle::test::detector_model_file(cfg.at("detector.model").get<std::string>()));
  const auto r = startle::test::run_startle({"eval", "trigger", "--data", sounds.string(), "--n", "8", "--seed", "2",
                                             "--min-s", "0.2", "--max-s", "0.5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  EXPECT_EQ(j.at("n"), 8);
  EXPECT_GE(j.at("heard").get<int>(), 7) << j.dump();
  EXPECT_LE(j.at("median_error_deg").get<double>(), 10.0) << j.dump();
  EXPECT_GE(j.at("clip_seconds").at("min").get<double>(), 0.2 - 1e-3);
  EXPECT_LE(j.at("clip_seconds").at("max").get<double>(), 0.5 + 1e-3);
}
