// One config, honoured: each setting has one key, the old duplicates are refused naming the key
// that replaced them, `startle config show` prints what runs, and each section's keys change
// what the real binary does (run-trial builds the same pipeline as serve and the benches).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/config/config_error.hpp"
#include "core/config/config_loader.hpp"
#include "tests/support/shipped_detector.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using startle::test::run_startle;

namespace {

struct Retired {
  std::string old_key, value, new_key;
};
// Every key that was merged into another or did nothing, with the key that replaced it.
const std::vector<Retired> kRetired = {
    {"pipeline.detector", "\"x.json\"", "detector.model"},
    {"pipeline.sound_model", "\"x.bin\"", "sound.model"},
    {"pipeline.motion_models", "\"x\"", "motion.models_dir"},
    {"pipeline.sensitivity", "0.7", "audio.sensitivity"},
    {"pipeline.control_period_s", "0.04", "kinematics.control_period_s"},
    {"pipeline.merge_bearing_deg", "8", "detector.merge_tolerance_deg"},
    {"detector.capture_offset_deg", "15", "kinematics.head_turn.capture_offset_deg"},
    {"detector.camera.hfov_deg", "60", "sim.camera"},
    {"sim.sample_rate", "16000", "audio.sample_rate"},
    {"audio.early_clip_s", "1.0", "audio.early_clips_s"},
    {"robot.naoqi.connect_timeout_s", "30", "never had an effect"},
};

std::vector<std::string> trial_args(const std::string& scenario, const std::vector<std::string>& sets) {
  std::vector<std::string> args = {"run-trial", "--scenario", scenario, "--seed", "4", "--json",
                                   "--set", "server.data_dir=" + startle::test::scratch_dir("sections-" + scenario).string()};
  for (const auto& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

#define REQUIRE_SHIPPED_MODELS()                                                                 \
  do {                                                                                           \
    const auto cfg = startle::config::load_config(startle::config::default_config_path());      \
    STARTLE_REQUIRE_PATH(cfg.at("sound.model").get<std::string>());                              \
    STARTLE_REQUIRE_PATH(cfg.at("motion.models_dir").get<std::string>());                        \
    STARTLE_REQUIRE_PATH(startle::test::detector_model_file(cfg.at("detector.model").get<std::string>()));                                \
  } while (0)

}  // namespace

TEST(RetiredKeys, ACommandRefusesEachOneAndNamesTheKeyThatReplacedIt) {
  for (const auto& r : kRetired) {
    const auto res = run_startle({"config", "show", "--json", "--set", r.old_key + "=" + r.value});
    EXPECT_EQ(res.exit_code, 2) << r.old_key;
    // The error names the key the user wrote (or its retired parent) and what to use instead.
    const std::string parent = r.old_key.substr(0, r.old_key.rfind('.'));
    EXPECT_TRUE(res.err.find(r.old_key) != std::string::npos || res.err.find(parent) != std::string::npos)
        << r.old_key << ": " << res.err;
    EXPECT_NE(res.err.find(r.new_key), std::string::npos) << r.old_key << ": " << res.err;
  }
}

TEST(RetiredKeys, AConfigFileOrAConfigUpdateWithOneIsRefusedToo) {
  const auto dir = startle::test::scratch_dir("retired-file");
  const auto file = dir / "old.json";
  std::ofstream(file) << R"({"pipeline": {"sensitivity": 0.7}})";
  try {
    startle::config::load_config(file);
    FAIL() << "pipeline.sensitivity was accepted";
  } catch (const startle::config::ConfigError& e) {
    EXPECT_EQ(e.json_path(), "pipeline.sensitivity");
    EXPECT_NE(e.reason().find("audio.sensitivity"), std::string::npos) << e.what();
  }
  // PUT /api/config validates through validate_config: the same refusal.
  EXPECT_THROW(startle::config::validate_config(json{{"sim", {{"sample_rate", 16000}}}}, "PUT /api/config", dir),
               startle::config::ConfigError);
  // Their replacements load.
  EXPECT_NO_THROW(startle::config::validate_config(
      json{{"audio", {{"sensitivity", 0.7}, {"sample_rate", 16000}}}, {"kinematics", {{"control_period_s", 0.04}}}},
      "PUT /api/config", dir));
}

TEST(ConfigShow, PrintsTheFileWithOverridesAndEveryDefault) {
  const auto res = run_startle({"config", "show", "--json", "--set", "audio.onset.emerge_db=12", "--set",
                                "server.operator_token=a-secret-token-123456"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const json c = res.last_json();
  EXPECT_DOUBLE_EQ(c.at("audio").at("onset").at("emerge_db").get<double>(), 12);  // the override
  EXPECT_EQ(c.at("server").at("port").get<int>(), 8080);                          // the file
  EXPECT_DOUBLE_EQ(c.at("detector").at("merge_tolerance_deg").get<double>(), 8);   // a default
  EXPECT_DOUBLE_EQ(c.at("kinematics").at("head_turn").at("capture_offset_deg").get<double>(), 15);
  EXPECT_TRUE(fs::path(c.at("detector").at("model").get<std::string>()).is_absolute());
  // Secrets are not printed.
  EXPECT_EQ(c.at("server").at("operator_token"), "(set)");
  EXPECT_EQ(res.out.find("a-secret-token-123456"), std::string::npos);
  for (const char* section : {"audio", "detector", "fusion", "kinematics", "motion", "pipeline", "robot", "sim", "sound"})
    EXPECT_TRUE(c.contains(section)) << section;

  const auto one = run_startle({"config", "show", "--json", "--section", "kinematics"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_TRUE(one.last_json().contains("head_turn"));
  EXPECT_FALSE(one.last_json().contains("kinematics"));
  const auto bad = run_startle({"config", "show", "--section", "nope"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("audio"), std::string::npos) << "the error lists the sections: " << bad.err;
}

// audio: the onset detector the trial runs is the configured one. With emerge_db = 80 the dog's
// bark never stands out of the room's noise far enough, so no trial starts.
TEST(ConfigSections, AudioOnsetSettingsReachTheWatcher) {
  REQUIRE_SHIPPED_MODELS();
  const auto res = run_startle(trial_args("dog_bark", {"audio.onset.emerge_db=80"}));
  EXPECT_EQ(res.exit_code, 1) << res.out << res.err;
  const json j = res.last_json();
  EXPECT_EQ(j.at("state"), "aborted");
  EXPECT_EQ(j.at("trial_started"), false);
  EXPECT_EQ(j.at("abort_reason"), "sound not detected");
  EXPECT_TRUE(j.at("views").empty());
}

// kinematics, sim, motion and pipeline in one trial: the side views look 25° either side, the
// trajectory keys are 40 ms apart, the pictures are 320×240, the generator runs at 25 fps and
// the fear class is the fixed one.
TEST(ConfigSections, KinematicsSimMotionAndPipelineSettingsShapeTheTrial) {
  REQUIRE_SHIPPED_MODELS();
  const auto res = run_startle(trial_args(
      "dog_bark", {"kinematics.head_turn.capture_offset_deg=25", "kinematics.control_period_s=0.04", "sim.camera.width=320",
                   "sim.camera.height=240", "motion.output_fps=25", "pipeline.fear_class.mode=fixed",
                   "pipeline.fear_class.fixed=cover_ears"}));
  ASSERT_EQ(res.exit_code, 0) << res.out << res.err;
  const json j = res.last_json();
  ASSERT_EQ(j.at("views").size(), 3u) << j.dump();
  const double centre = j["views"][0]["yaw_deg"].get<double>();
  EXPECT_NEAR(j["views"][1]["yaw_deg"].get<double>() - centre, -25, 1e-6) << j["views"].dump();
  EXPECT_NEAR(j["views"][2]["yaw_deg"].get<double>() - centre, 25, 1e-6) << j["views"].dump();
  for (const auto& v : j["views"]) {
    EXPECT_EQ(v.at("width").get<int>(), 320);
    EXPECT_EQ(v.at("height").get<int>(), 240);
    EXPECT_TRUE(v.at("detections").is_array());
  }
  EXPECT_EQ(j.at("motion").at("fear_class"), "cover_ears");
  EXPECT_DOUBLE_EQ(j["motion"].at("human_fps").get<double>(), 25);
  EXPECT_NEAR(j["motion"].at("joint_period_s").get<double>(), 0.04, 1e-6);
}

// kinematics.head_turn.reaim_min_deg: a baby's cry from a TV at -30° in a reverberant room. Its
// first 15 ms localise it wrongly, usually behind the robot (audio.doa_early_min_front_back=0 keeps
// the first direction on them); by default the turn is re-aimed on the 150 ms direction and the
// robot finds the TV; with re-aiming off (180) it looks where the first 15 ms said.
TEST(ConfigSections, TheReaimSettingDecidesWhetherTheRobotCorrectsItsFirstTurn) {
  REQUIRE_SHIPPED_MODELS();
  const auto reaimed = run_startle(trial_args("tv_baby_cry", {"audio.doa_early_min_front_back=0"}));
  ASSERT_EQ(reaimed.exit_code, 0) << reaimed.out << reaimed.err;
  const json a = reaimed.last_json();
  EXPECT_NEAR(a["views"][0]["yaw_deg"].get<double>(), -30, 10) << a["views"].dump();
  EXPECT_EQ(a.at("verdict"), "television");
  const auto first_only = run_startle(trial_args("tv_baby_cry", {"audio.doa_early_min_front_back=0", "kinematics.head_turn.reaim_min_deg=180"}));
  ASSERT_EQ(first_only.exit_code, 0) << first_only.out << first_only.err;
  const json b = first_only.last_json();
  // Without re-aiming the pictures are taken where the first 15 ms pointed. That direction is
  // wrong, but not always by the same amount: usually behind the robot (then the TV is out of
  // view), in a slow sanitizer build once 27° off (then the TV is in a side view). Either way
  // it is further off than reaim_min_deg, so re-aiming is what put run `a`'s views on the TV.
  const double first_off = std::abs(b["views"][0]["yaw_deg"].get<double>() + 30);
  EXPECT_GT(first_off, 10) << b["views"].dump();
  if (first_off > 90) {
    EXPECT_EQ(b.at("verdict"), "not in view") << b["views"].dump();
  }
}

// audio.doa_early_min_front_back and doa_early_max_window_s: a knock at a door at 35°, with
// re-aiming off so that the first direction is where the pictures are taken. The knock's first
// 15 ms (the knuckle's low thump) cannot tell front from back; by default the watcher waits for
// the click (up to 50 ms) and the robot turns to the door at once; without waiting (0), or when
// it may wait no longer than the first window, it turns to the wall behind.
TEST(ConfigSections, TheFirstDirectionWaitsUntilItsFrontAndBackAreTold) {
  REQUIRE_SHIPPED_MODELS();
  const std::string no_reaim = "kinematics.head_turn.reaim_min_deg=180";
  const auto waited = run_startle(trial_args("knock_at_the_door", {no_reaim}));
  ASSERT_EQ(waited.exit_code, 0) << waited.out << waited.err;
  const json a = waited.last_json();
  // On 25 ms of a knock in the room's noise the direction is good to about ±12°: where the knock
  // lands in the simulated noise moves it (33.5° to 47.3° over 16 release runs, once 46.8° under
  // the sanitizers), always with the door in the centre picture and far from the hasty runs' >90°.
  EXPECT_NEAR(a["views"][0]["yaw_deg"].get<double>(), 35, 20) << a["views"].dump();
  EXPECT_EQ(a.at("verdict"), "door") << a["views"].dump();
  EXPECT_GT(a["timings_ms"]["onset_to_first_command_ms"].get<double>(), 15) << "the first command waited for more than 15 ms of sound";
  for (const std::string& key : {std::string("audio.doa_early_min_front_back=0"), std::string("audio.doa_early_max_window_s=0.015")}) {
    const auto hasty = run_startle(trial_args("knock_at_the_door", {no_reaim, key}));
    ASSERT_EQ(hasty.exit_code, 0) << hasty.out << hasty.err;
    const json b = hasty.last_json();
    EXPECT_GT(std::abs(b["views"][0]["yaw_deg"].get<double>() - 35), 90) << key << ": " << b["views"].dump();
    EXPECT_EQ(b.at("verdict"), "not in view") << key << ": " << b["views"].dump();
  }
}

// detector, sound and fusion: the models and tables come from their own sections (a missing file
// there stops the command with an error naming it, before any trial).
TEST(ConfigSections, DetectorSoundAndFusionFilesComeFromTheirSections) {
  const auto dir = startle::test::scratch_dir("sections-files");
  for (const std::string key : {"detector.model", "sound.model", "fusion.relations"}) {
    const std::string missing = (dir / ("missing-" + key + ".json")).string();
    const auto res = run_startle(trial_args("dog_bark", {key + "=" + missing}));
    EXPECT_NE(res.exit_code, 0) << key;
    EXPECT_NE(res.err.find("missing-" + key), std::string::npos) << key << ": " << res.err;
  }
  // The benches take the same keys when no --model is given.
  const auto bench = run_startle({"bench", "detector", "--runs", "1", "--warmup", "0", "--json", "--set",
                                  "detector.model=" + (dir / "missing-bench.json").string()});
  EXPECT_NE(bench.exit_code, 0);
  EXPECT_NE(bench.err.find("missing-bench.json"), std::string::npos) << bench.err;
  const auto bench_sound = run_startle({"bench", "sound", "--repeats", "1", "--json", "--set",
                                        "sound.model=" + (dir / "missing-sound.bin").string()});
  EXPECT_NE(bench_sound.exit_code, 0);
  EXPECT_NE(bench_sound.err.find("missing-sound.bin"), std::string::npos) << bench_sound.err;
}

// sound.early_min_probability and audio.early_clips_s decide which clip names the sound; `eval sound
// --early-policy` scores real recordings the way a trial hears them. Early always (threshold 0):
// every answer is the early clip's; no early clip: every answer is the full clip's.
TEST(ConfigSections, TheEarlyDecisionSettingsChooseWhichClipNamesTheSound) {
  REQUIRE_SHIPPED_MODELS();
  const auto sounds = startle::test::data_dir() / "sounds";
  STARTLE_REQUIRE_PATH(sounds / "metadata.csv");
  auto policy = [&](std::vector<std::string> set) {
    std::vector<std::string> args = {"eval", "sound", "--data", sounds.string(), "--early-policy", "--json"};
    for (const auto& s : set) args.insert(args.end(), {"--set", s});
    const auto r = run_startle(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.last_json();
  };
  const json always = policy({"sound.early_min_probability=0"});
  EXPECT_DOUBLE_EQ(always["early_policy"]["early_share"].get<double>(), 1.0);
  // Threshold 0: the first decision point always decides, at its time after the onset.
  const json first_point = always["early_policy"]["points"].at(0);
  EXPECT_DOUBLE_EQ(first_point["decided_share"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(always["early_policy"]["decision_after_onset_s_median"].get<double>(), first_point["after_s"].get<double>());
  EXPECT_DOUBLE_EQ(always["accuracy"].get<double>(), always["early_policy"]["accuracy_early_clip"].get<double>());
  const json never = policy({"audio.early_clips_s=[]"});
  EXPECT_DOUBLE_EQ(never["early_policy"]["early_share"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(never["accuracy"].get<double>(), never["early_policy"]["accuracy_full_clip"].get<double>());
  EXPECT_DOUBLE_EQ(never["early_policy"]["decision_after_onset_s_median"].get<double>(), never["early_policy"]["full_clip_s"].get<double>());
  // The first second alone is a worse answer than the full clip on real recordings.
  EXPECT_LT(always["early_policy"]["accuracy_early_clip"].get<double>(), always["early_policy"]["accuracy_full_clip"].get<double>());
  // sound.early_agree_min_probability: at 0 any two early clips in a row that name the same class
  // decide, so more recordings are decided early than with agreement off (1), and only on the
  // later points (the first clip has no predecessor to agree with).
  const json agree_any = policy({"sound.early_agree_min_probability=0"});
  const json agree_off = policy({"sound.early_agree_min_probability=1"});
  EXPECT_EQ(agree_any["early_policy"]["early_agree_min_probability"].get<double>(), 0.0);
  EXPECT_GT(agree_any["early_policy"]["early_share"].get<double>(), agree_off["early_policy"]["early_share"].get<double>());
  EXPECT_DOUBLE_EQ(agree_any["early_policy"]["points"].at(0)["decided_share"].get<double>(),
                   agree_off["early_policy"]["points"].at(0)["decided_share"].get<double>());
  EXPECT_GT(agree_any["early_policy"]["points"].at(1)["decided_share"].get<double>(),
            agree_off["early_policy"]["points"].at(1)["decided_share"].get<double>());
}

// `eval sound --per-file` lists each scored clip with the model's answer; the list agrees with
// the summary (its share of right answers is the accuracy) and p is the most likely class's.
TEST(EvalSoundCommand, PerFileListsEveryClipsAnswer) {
  REQUIRE_SHIPPED_MODELS();
  const auto sounds = startle::test::data_dir() / "sounds";
  STARTLE_REQUIRE_PATH(sounds / "metadata.csv");
  const auto r = run_startle({"eval", "sound", "--data", sounds.string(), "--per-file", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = r.last_json();
  const auto& files = j.at("files");
  ASSERT_EQ(files.size(), j.at("n").get<std::size_t>());
  int right = 0;
  for (const auto& f : files) {
    right += f.at("predicted") == f.at("label") ? 1 : 0;
    EXPECT_GE(f.at("p").get<double>(), f.at("p_label").get<double>()) << f.dump();
    if (f.at("predicted") == f.at("label")) {
      EXPECT_DOUBLE_EQ(f.at("p").get<double>(), f.at("p_label").get<double>());
    }
    EXPECT_TRUE(std::filesystem::exists(f.at("file").get<std::string>())) << f.dump();
  }
  EXPECT_DOUBLE_EQ(static_cast<double>(right) / files.size(), j.at("accuracy").get<double>());
  EXPECT_FALSE(run_startle({"eval", "sound", "--data", sounds.string(), "--json"}).last_json().contains("files"));
}
