// The audio eval/bench commands, end to end on a tiny synthetic dataset (fast), plus their
// error handling. The acceptance numbers come from running them on ../shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/audio/audio_io.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::audio;
namespace fs = std::filesystem;

namespace {

fs::path make_dataset() {
  const fs::path dir = startle::test::scratch_dir("audio-cmd-data") / "sounds";
  fs::create_directories(dir / "clapping");
  fs::create_directories(dir / "_background");
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int k = 0; k < 2; ++k) {
    AudioClip c;
    c.channels.assign(1, std::vector<float>(16000, 0.0f));
    for (std::size_t i = 4000; i < c.frames(); ++i) c.channels[0][i] = 0.3f * g(rng) * std::exp(-(i - 4000.0f) / 2000.0f);
    write_audio(dir / "clapping" / ("clap" + std::to_string(k) + ".flac"), c);
  }
  AudioClip b;
  b.channels.assign(1, std::vector<float>(16000, 0.0f));
  for (auto& v : b.channels[0]) v = 0.05f * g(rng);
  write_audio(dir / "_background" / "noise.flac", b);
  return dir;
}

}  // namespace

TEST(AudioCommands, EvalDoaOnsetBenchProduceTheirKeys) {
  const fs::path data = make_dataset();
  auto doa = startle::test::run_startle({"eval", "doa", "--data", data.string(), "--n", "4", "--rt60", "0.3", "--snr", "20", "--json"});
  ASSERT_EQ(doa.exit_code, 0) << doa.err;
  const auto j = doa.last_json();
  for (const char* k : {"median_error_deg", "p90_error_deg", "front_back_confusion", "n"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j.size(), 5u);
  EXPECT_EQ(j["n"], 4);
  EXPECT_EQ(j["suppressor"], false);
  EXPECT_LT(j["median_error_deg"].get<double>(), 20.0);
  // With the watcher's noise suppressor on, the DOA runs on the suppressed stream, and still finds the sound.
  auto doa_ns = startle::test::run_startle({"eval", "doa", "--data", data.string(), "--n", "4", "--rt60", "0.3", "--snr", "20",
                                            "--noise", "fan", "--set", "audio.suppressor.enabled=true", "--json"});
  ASSERT_EQ(doa_ns.exit_code, 0) << doa_ns.err;
  EXPECT_EQ(doa_ns.last_json()["suppressor"], true);
  EXPECT_LT(doa_ns.last_json()["median_error_deg"].get<double>(), 20.0);

  auto onset = startle::test::run_startle({"eval", "onset", "--data", data.string(), "--minutes", "0.05", "--json"});
  ASSERT_EQ(onset.exit_code, 0) << onset.err;
  const auto o = onset.last_json();
  EXPECT_EQ(o.size(), 4u);
  EXPECT_EQ(o["suppressor"], false);
  EXPECT_DOUBLE_EQ(o["hit_rate"].get<double>(), 1.0);  // two sharp synthetic onsets
  EXPECT_LT(std::abs(o["onset_error_ms_median"].get<double>()), 10.0);
  EXPECT_TRUE(o.contains("false_alarms_per_10min"));

  auto bench = startle::test::run_startle({"bench", "audio", "--data", data.string(), "--trials", "2", "--repeats", "1", "--json"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  const auto b = bench.last_json();
  EXPECT_EQ(b.size(), 2u);
  EXPECT_GT(b["latency_ms_median"].get<double>(), 0.0);
  EXPECT_GT(b["cpu_s_per_audio_s"].get<double>(), 0.0);
}

TEST(AudioCommands, BadArguments) {
  const fs::path missing = startle::test::scratch_dir("audio-cmd-missing") / "nope";
  EXPECT_EQ(startle::test::run_startle({"eval", "doa", "--data", missing.string(), "--json"}).exit_code, 1);
  EXPECT_EQ(startle::test::run_startle({"eval", "onset", "--data", missing.string(), "--json"}).exit_code, 1);
  EXPECT_EQ(startle::test::run_startle({"eval", "doa", "--data", missing.string(), "--n", "0"}).exit_code, 2);
  EXPECT_EQ(startle::test::run_startle({"eval", "onset", "--data", missing.string(), "--min-rise", "30", "--max-rise", "20"}).exit_code, 2);
  EXPECT_EQ(startle::test::run_startle({"bench", "audio", "--trials", "0"}).exit_code, 2);
  EXPECT_EQ(startle::test::run_startle({"bench", "audio", "--data", missing.string()}).exit_code, 1);
  // An empty dataset folder is an error, not a crash or a NaN result.
  const fs::path empty = startle::test::scratch_dir("audio-cmd-empty");
  EXPECT_EQ(startle::test::run_startle({"eval", "doa", "--data", empty.string(), "--json"}).exit_code, 1);
}
