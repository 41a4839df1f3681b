// The onset evaluation on a tiny synthetic dataset: sharp bursts are hits with a small error,
// a slow fade-in is not detected (not sudden), and bad options are errors.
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
  EXPECT_THROW(loop_to(std::vector<float>(2, 0.0f), 100, 0, 16000), AudioError);
}
