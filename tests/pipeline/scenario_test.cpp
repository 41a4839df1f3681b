#include "core/pipeline/scenario.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/audio/audio_io.hpp"
#include "core/config/config_loader.hpp"
#include "tests/support/shipped_detector.hpp"
#include "core/config/config_error.hpp"
#include "core/fusion/relation_table.hpp"
#include "server/product/product_pipeline.hpp"
#include "core/robot/scene_camera.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

using namespace startle;
using namespace startle::pipeline;

namespace {
std::filesystem::path scenario_dir() { return test::source_dir() / "config" / "scenarios"; }
}  // namespace

TEST(Scenarios, ShippedScenariosAreValidAndCoverNotInView) {
  const auto all = load_scenarios(scenario_dir());
  ASSERT_GE(all.size(), 9u);
  const auto table = fusion::RelationTable::load(test::source_dir() / "config" / "relations.json");
  bool not_in_view = false;
  std::set<std::string> verdicts, classes;
  for (const auto& s : all) {
    verdicts.insert(s.expected_verdict);
    classes.insert(s.sound_class);
    SCOPED_TRACE(s.name);
    EXPECT_FALSE(s.sound_source.empty()) << "say where the sound comes from";
    EXPECT_EQ(s.sound_file.string().rfind("/usr/share/", 0), 0u) << "sounds come from Debian packages";
    EXPECT_EQ(s.sound_file.string().find("shared"), std::string::npos);
    EXPECT_TRUE(s.expected_verdict == fusion::kNotInView || table.knows_object(s.expected_verdict));
    if (s.expected_verdict != fusion::kNotInView) {
      EXPECT_TRUE(table.related(s.expected_verdict, s.sound_class));
    }
    not_in_view |= s.expected_verdict == fusion::kNotInView;
    EXPECT_FALSE(s.objects.empty());
  }
  EXPECT_TRUE(not_in_view);
  // What config/scenarios/README.md promises: all five of Table 1's objects and seven sound classes.
  for (const char* object : {"dog", "human", "window", "television", "door"}) EXPECT_TRUE(verdicts.count(object)) << object;
  EXPECT_GE(classes.size(), 7u);
  EXPECT_EQ(find_scenario(scenario_dir(), "dog_bark").azimuth_deg, 35);
  EXPECT_THROW(find_scenario(scenario_dir(), "nope"), std::invalid_argument);
}

TEST(Scenarios, SoundsAndPhotosAreInstalled) {
  for (const auto& s : load_scenarios(scenario_dir())) {
    SCOPED_TRACE(s.name);
    STARTLE_REQUIRE_PATH(s.sound_file);  // installed by scripts/setup.sh
    const auto clip = audio::read_audio_resampled(s.sound_file, 16000, true);
    EXPECT_GT(clip.duration_s(), 0.2);
    for (const auto& o : s.objects) STARTLE_REQUIRE_PATH(o.photo);
    // The scene renders, and the object at the sound's azimuth is in the view looking there.
    robot::SceneCameraSpec spec;
    spec.objects = s.objects;
    const robot::SceneCamera cam(spec);
    const auto view = cam.render(s.azimuth_deg);
    cv::Mat grey, plain(view.size(), view.type(), spec.wall_bgr);
    cv::absdiff(view, plain, grey);
    EXPECT_GT(cv::countNonZero(grey.reshape(1)), 1000);
  }
}

TEST(Scenarios, BadFilesGiveClearErrors) {
  const auto dir = test::scratch_dir("bad-scenarios");
  std::ofstream(dir / "a.json") << R"({"name": "x", "sound": {"file": "a.wav", "class": "dog_bark", "azimuth_deg": 500},
                                       "scene": {"objects": []}, "expected_verdict": "dog"})";
  try {
    load_scenario(dir / "a.json");
    FAIL() << "azimuth 500 accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("azimuth_deg"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "b.json") << "{not json";
  EXPECT_THROW(load_scenario(dir / "b.json"), config::ConfigError);
  std::ofstream(dir / "c.json") << R"({"name": "x", "sound": {"file": "a.wav", "class": "c", "azimuth_deg": 0},
    "scene": {"objects": [{"object": "dog", "photo": "p.jpg", "azimuth_deg": 0, "crop": [0.5, 0, 0.7, 1]}]},
    "expected_verdict": "dog", "surprise": 1})";
  EXPECT_THROW(load_scenario(dir / "c.json"), config::ConfigError);
}

// End to end: every default scenario through `startle run-trial` with the real models, real
// images and SimRobot gives its expected verdict.
TEST(ScenariosEndToEnd, EveryScenarioGivesItsExpectedVerdict) {
  const auto cfg = config::load_config(config::default_config_path());
  STARTLE_REQUIRE_PATH(cfg.at("sound.model").get<std::string>());
  STARTLE_REQUIRE_PATH(cfg.at("motion.models_dir").get<std::string>());
  STARTLE_REQUIRE_PATH(startle::test::detector_model_file(cfg.at("detector.model").get<std::string>()));  // made by scripts/setup.sh
  for (const auto& s : load_scenarios(scenario_dir())) {
    SCOPED_TRACE(s.name);
    STARTLE_REQUIRE_PATH(s.sound_file);
    const auto r = test::run_startle({"run-trial", "--scenario", s.name, "--seed", "3", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = r.last_json();
    for (const char* k : {"verdict", "state", "sentence", "sound", "views", "motion", "pairs", "timings_ms"})
      EXPECT_TRUE(j.contains(k)) << k;
    EXPECT_EQ(j.size(), 8u);
    EXPECT_EQ(j["state"], "done");
    ASSERT_EQ(j["views"].size(), 3u);
    // The default side views: 15° either side of the sound (kinematics.head_turn.capture_offset_deg).
    EXPECT_NEAR(j["views"][2]["yaw_deg"].get<double>() - j["views"][1]["yaw_deg"].get<double>(), 30, 1e-6);
    EXPECT_EQ(j["verdict"], s.expected_verdict) << r.out;
    EXPECT_NEAR(j["sound"]["azimuth_deg"].get<double>(), s.azimuth_deg, 15.0);
    EXPECT_EQ(j["sound"]["classes"][0]["name"], s.sound_class) << "the default classifier must recognise the scenario's sound";
  }
}

TEST(RunTrialCommand, RejectsUnknownScenario) {
  const auto r = test::run_startle({"run-trial", "--scenario", "no_such_scenario", "--json"});
  EXPECT_NE(r.exit_code, 0);
  const auto r2 = test::run_startle({"run-trial", "--json"});
  EXPECT_NE(r2.exit_code, 0);  // --scenario is required
}

// `bench trial` runs the product pipeline from the config, and with --baseline-set a second one
// beside it: here the early clip against none. The early pipeline decides the dog's bark on its
// first second; the baseline cannot decide before its full clip (audio.post_onset_s = 2.5 s) is in.
TEST(BenchTrialCommand, ReportsVerdictTimeAndAccuracyAgainstABaselineConfig) {
  const auto cfg = config::load_config(config::default_config_path());
  STARTLE_REQUIRE_PATH(cfg.at("sound.model").get<std::string>());
  STARTLE_REQUIRE_PATH(cfg.at("motion.models_dir").get<std::string>());
  STARTLE_REQUIRE_PATH(startle::test::detector_model_file(cfg.at("detector.model").get<std::string>()));
  const auto r = test::run_startle({"bench", "trial", "--n", "1", "--scenario", "dog_bark", "--baseline-set",
                                    "audio.early_clips_s=[]", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  for (const char* k : {"onset_to_first_command_ms", "onset_to_verdict_ms", "verdict_accuracy", "early_decision_share",
                        "baseline", "onset_to_verdict_ratio"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["completed"], 1);
  EXPECT_EQ(j["verdict_accuracy"], 1.0);
  EXPECT_EQ(j["early_decision_share"], 1.0);
  EXPECT_EQ(j["baseline"]["early_decision_share"], 0.0);
  EXPECT_EQ(j["baseline"]["verdict_accuracy"], 1.0);
  EXPECT_GE(j["baseline"]["onset_to_verdict_ms"].get<double>(), 2500.0);
  // Compared in one run (machine load moves both alike): deciding on the first second is sooner,
  // by at least most of the 1.5 s the baseline waits for.
  EXPECT_LT(j["onset_to_verdict_ratio"].get<double>(), 1.0);
  EXPECT_GT(j["baseline"]["onset_to_verdict_ms"].get<double>() - j["onset_to_verdict_ms"].get<double>(), 1000.0);
}
