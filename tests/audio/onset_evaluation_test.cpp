// The onset evaluation on a tiny synthetic dataset: sharp bursts are hits with a small error,
// a slow fade-in is not detected (not sudden), a quieter start split off by a short dip is
// reported as such, and bad options are errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/audio/audio_io.hpp"
#include "core/audio/onset_evaluation.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::audio;
namespace fs = std::filesystem;

namespace {

struct TinySet {
  std::vector<DatasetClip> clips, backgrounds;
};

TinySet make_set() {
  const fs::path dir = startle::test::scratch_dir("onset-eval-data");
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.0f, 1.0f);
  TinySet set;
  for (int k = 0; k < 3; ++k) {
    AudioClip c;
    c.channels.assign(1, std::vector<float>(12000, 0.0f));
    const std::size_t at = 2000 + 500 * static_cast<std::size_t>(k);
    for (std::size_t i = at; i < c.frames(); ++i) c.channels[0][i] = 0.3f * g(rng) * std::exp(-static_cast<float>(i - at) / 3000.0f);
    const fs::path p = dir / ("burst" + std::to_string(k) + ".wav");
    write_wav(p, c);
    set.clips.push_back({p, "burst"});
  }
  AudioClip fade;  // 3 s linear fade-in: loud but not sudden
  fade.channels.assign(1, std::vector<float>(56000, 0.0f));
  for (std::size_t i = 0; i < fade.frames(); ++i) fade.channels[0][i] = 0.3f * g(rng) * std::min(1.0f, static_cast<float>(i) / 48000.0f);
  write_wav(dir / "zfade.wav", fade);
  set.clips.push_back({dir / "zfade.wav", "fade"});
  AudioClip b;
  b.channels.assign(1, std::vector<float>(16000, 0.0f));
  for (auto& v : b.channels[0]) v = 0.05f * g(rng);
  write_wav(dir / "bg.wav", b);
  set.backgrounds.push_back({dir / "bg.wav", "_background"});
  return set;
}

}  // namespace

TEST(OnsetEvaluation, BurstsHitFadeMissed) {
  const TinySet set = make_set();
  OnsetEvalOptions o;
  o.minutes = 0.1;
  o.lead_s = 1.5;
  const OnsetEvalResult r = evaluate_onsets(set.clips, set.backgrounds, AudioSettings{}, o);
  ASSERT_EQ(r.clips.size(), 4u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(r.clips[k].hit(o.tolerance_ms)) << k << ": error " << r.clips[k].error_ms;
    EXPECT_NEAR(r.clips[k].truth_s, (2000.0 + 500.0 * static_cast<double>(k)) / 16000, 0.002);
  }
  EXPECT_FALSE(r.clips[3].detected);
  EXPECT_DOUBLE_EQ(r.hit_rate(o.tolerance_ms), 0.75);
  EXPECT_NEAR(r.background_s, 4 * (1.5 - 0.05) + 6.0, 0.01);
  // The folds split the clips by index, each clip scored the same as in the whole run.
  o.fold = 1;
  o.minutes = 0;
  const OnsetEvalResult odd = evaluate_onsets(set.clips, set.backgrounds, AudioSettings{}, o);
  ASSERT_EQ(odd.clips.size(), 2u);
  EXPECT_DOUBLE_EQ(odd.clips[0].error_ms, r.clips[1].error_ms);
}

// 30 ms of noise 18 dB under the peak, a 3 ms dip to silence, then the loud burst: the detector
// finds the quieter start; the truth (dips ≤ 1 ms) begins at the burst, so the onset is early
// with the clip itself, not the background, in between. A 5 ms gap tolerance joins the two.
TEST(OnsetEvaluation, QuieterStartSplitOffByADip) {
  const fs::path dir = startle::test::scratch_dir("onset-eval-dip");
  std::mt19937 rng(9);
  std::normal_distribution<float> g(0.0f, 1.0f);
  AudioClip c;
  c.channels.assign(1, std::vector<float>(12000, 0.0f));
  const std::size_t pre = 2000, burst = pre + 480 + 48;
  for (std::size_t i = pre; i < pre + 480; ++i) c.channels[0][i] = 0.3f * std::pow(10.0f, -18.0f / 20.0f) * g(rng);
  for (std::size_t i = burst; i < c.frames(); ++i) c.channels[0][i] = 0.3f * g(rng) * std::exp(-static_cast<float>(i - burst) / 3000.0f);
  write_wav(dir / "dip.wav", c);
  TinySet set = make_set();
  const std::vector<DatasetClip> clips{{dir / "dip.wav", "dip"}};
  OnsetEvalOptions o;
  o.minutes = 0;
  o.lead_s = 1.5;
  o.min_rise_db = o.max_rise_db = 30;
  const OnsetEvalResult split = evaluate_onsets(clips, set.backgrounds, AudioSettings{}, o);
  ASSERT_EQ(split.clips.size(), 1u);
  const OnsetClipResult& r = split.clips[0];
  ASSERT_TRUE(r.detected);
  EXPECT_NEAR(r.truth_s, static_cast<double>(burst) / 16000, 0.002);
  EXPECT_NEAR(r.error_ms, -1000.0 * (burst - pre) / 16000, 3.0);
  EXPECT_GT(r.clip_db_between, o.emerge_db);
  EXPECT_GT(r.clip_db_between, r.background_db_between + 5);
  o.truth_gap_ms = 5;
  const OnsetEvalResult joined = evaluate_onsets(clips, set.backgrounds, AudioSettings{}, o);
  EXPECT_NEAR(joined.clips[0].truth_s, static_cast<double>(pre) / 16000, 0.002);
  EXPECT_TRUE(joined.clips[0].hit(o.tolerance_ms)) << joined.clips[0].error_ms;
}

TEST(OnsetEvaluation, BadOptions) {
  const TinySet set = make_set();
  OnsetEvalOptions o;
  o.min_rise_db = 10;  // below loud_db: the truth could not exist
  EXPECT_THROW(evaluate_onsets(set.clips, set.backgrounds, AudioSettings{}, o), AudioError);
  o = {};
  o.fold = 3;
  EXPECT_THROW(evaluate_onsets(set.clips, set.backgrounds, AudioSettings{}, o), AudioError);
  o = {};
  EXPECT_THROW(evaluate_onsets(set.clips, {}, AudioSettings{}, o), AudioError);
  o.truth_gap_ms = -1;
  EXPECT_THROW(evaluate_onsets(set.clips, set.backgrounds, AudioSettings{}, o), AudioError);
  EXPECT_THROW(loop_to(std::vector<float>(2, 0.0f), 100, 0, 16000), AudioError);
}
