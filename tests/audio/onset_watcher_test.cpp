#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/audio/audio_settings.hpp"
#include "core/audio/clip_dataset.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/onset_detector.hpp"
#include "core/audio/sound_watcher.hpp"
#include "core/audio/watcher_replay.hpp"

using namespace startle::audio;

namespace {

std::vector<float> noise(std::size_t n, float rms, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0.0f, rms);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

float db_to_amp(double db) { return static_cast<float>(std::pow(10.0, db / 20.0)); }

// Background at −60 dBFS with a loud noise burst (−25 dBFS) starting at `onset`.
std::vector<float> scene(std::size_t n, std::size_t onset, unsigned seed) {
  auto v = noise(n, db_to_amp(-60), seed);
  const auto b = noise(n - onset, db_to_amp(-25), seed + 1);
  for (std::size_t i = onset; i < n; ++i) v[i] += b[i - onset];
  return v;
}

}  // namespace

TEST(OnsetDetector, SampleAccurateOnsetAnyBlockSize) {
  const std::size_t onset = 48000 + 37;
  const auto s = scene(64000, onset, 1);
  for (std::size_t block : {1u, 37u, 160u, 2720u, 64000u}) {
    OnsetDetector d(OnsetConfig{});
    std::vector<Onset> found;
    for (std::size_t i = 0; i < s.size(); i += block) {
      auto f = d.push(s.data() + i, std::min(block, s.size() - i));
      found.insert(found.end(), f.begin(), f.end());
    }
    ASSERT_EQ(found.size(), 1u) << "block " << block;
    EXPECT_NEAR(static_cast<double>(found[0].sample), static_cast<double>(onset), 16) << "block " << block;  // ≤ 1 ms
    EXPECT_NEAR(found[0].floor_dbfs, -61, 3);
    EXPECT_GT(found[0].level_dbfs, -30);
  }
}

TEST(OnsetDetector, NeedsLoudAndSudden) {
  // Loud but slow: a 2 s linear fade-in to −20 dBFS never rises 10 dB within 50 ms... except
  // at its very start, where it is still far below the absolute threshold.
  std::vector<float> slow = noise(80000, db_to_amp(-60), 3);
  const auto loud = noise(80000, db_to_amp(-20), 4);
  for (std::size_t i = 16000; i < slow.size(); ++i) slow[i] += loud[i] * std::min(1.0f, static_cast<float>(i - 16000) / 32000.0f);
  OnsetDetector d(OnsetConfig{});
  EXPECT_TRUE(d.push(slow).empty());
  // Sudden but quiet: a burst to −50 dBFS over a −70 dBFS floor is below the −45 dBFS threshold.
  auto quiet = noise(48000, db_to_amp(-70), 5);
  const auto q = noise(16000, db_to_amp(-50), 6);
  for (std::size_t i = 0; i < q.size(); ++i) quiet[32000 + i] += q[i];
  OnsetDetector d2(OnsetConfig{});
  EXPECT_TRUE(d2.push(quiet).empty());
  // The same with high sensitivity (threshold −65 dBFS) triggers.
  OnsetDetector d3(apply_sensitivity(OnsetConfig{}, 1.0));
  EXPECT_EQ(d3.push(quiet).size(), 1u);
}

// Sensitivity is monotonic: the mapped threshold and rise both fall, and on a fixed set of
// bursts (spaced beyond the refractory time, levels −70…−20 dBFS, attacks 0…60 ms) every burst
// found at one sensitivity is found at every higher one.
TEST(OnsetDetector, SensitivityIsMonotonic) {
  const std::size_t spacing = 4 * 16000, n_bursts = 12;
  auto s = noise(spacing * (n_bursts + 1), db_to_amp(-72), 21);
  std::vector<std::size_t> starts;
  for (std::size_t b = 0; b < n_bursts; ++b) {
    const std::size_t at = spacing * (b + 1) - 16000;
    const double level = -70 + 50.0 * static_cast<double>(b % 6) / 5.0;
    const double attack = 0.012 * static_cast<double>(b / 6 * 5);  // 0 or 60 ms linear attack
    const auto burst = noise(8000, db_to_amp(level), 100 + static_cast<unsigned>(b));
    for (std::size_t i = 0; i < burst.size(); ++i) {
      const double ramp = attack > 0 ? std::min(1.0, static_cast<double>(i) / (attack * 16000)) : 1.0;
      s[at + i] += static_cast<float>(ramp) * burst[i];
    }
    starts.push_back(at);
  }
  std::vector<std::vector<bool>> found;
  double last_thr = 1e9, last_rise = 1e9;
  for (double sens = 0.0; sens <= 1.0001; sens += 0.1) {
    const OnsetConfig c = apply_sensitivity(OnsetConfig{}, sens);
    EXPECT_LT(c.threshold_dbfs, last_thr);
    EXPECT_LT(c.rise_db, last_rise);
    last_thr = c.threshold_dbfs, last_rise = c.rise_db;
    OnsetDetector d(c);
    std::vector<bool> hit(n_bursts, false);
    for (const Onset& o : d.push(s))
      for (std::size_t b = 0; b < n_bursts; ++b)
        if (o.sample + 800 >= starts[b] && o.sample < starts[b] + 8000) hit[b] = true;
    found.push_back(hit);
  }
  for (std::size_t k = 1; k < found.size(); ++k)
    for (std::size_t b = 0; b < n_bursts; ++b) EXPECT_TRUE(!found[k - 1][b] || found[k][b]) << "burst " << b << " lost at step " << k;
  const auto count = [](const std::vector<bool>& v) { return std::count(v.begin(), v.end(), true); };
  EXPECT_LT(count(found.front()), count(found.back()));  // the range actually matters
  EXPECT_GE(count(found.back()), 8);
}

// The refined onset of sounds with a sharp and with a 20 ms exponential attack, against the
// truth computed independently on the clean signal (loud_onset_sample).
TEST(OnsetDetector, RefinedOnsetMatchesCleanTruth) {
  for (double attack_s : {0.0, 0.02}) {
    for (unsigned seed = 0; seed < 4; ++seed) {
      const std::size_t at = 40000 + 13 * seed;
      std::vector<float> clean(64000, 0.0f);
      const auto b = noise(clean.size() - at, db_to_amp(-25), 300 + seed);
      for (std::size_t i = 0; i < b.size(); ++i) {
        const double t = static_cast<double>(i) / 16000;
        const double g = attack_s > 0 ? std::pow(10.0, std::max(-40.0, -40.0 * (1 - t / attack_s)) / 20.0) : 1.0;
        clean[at + i] = static_cast<float>(g * b[i]);
      }
      const std::size_t truth = loud_onset_sample(clean, 16000, -60, 15, 5);
      auto mix = noise(clean.size(), db_to_amp(-60), 400 + seed);
      for (std::size_t i = 0; i < mix.size(); ++i) mix[i] += clean[i];
      OnsetDetector d(OnsetConfig{});
      const auto found = d.push(mix);
      ASSERT_EQ(found.size(), 1u) << "attack " << attack_s << " seed " << seed;
      EXPECT_NEAR(static_cast<double>(found[0].sample), static_cast<double>(truth), 0.003 * 16000) << "attack " << attack_s;
      EXPECT_GE(found[0].trigger_sample, found[0].sample);
    }
  }
}

TEST(LoudOnsetSample, TruthFromCleanEnvelope) {
  // Silence, then a −30 dBFS tone at 1000: onset there (to the 1 ms envelope's half width).
  std::vector<float> x(16000, 0.0f);
  for (std::size_t i = 1000; i < 3000; ++i) x[i] = db_to_amp(-27) * static_cast<float>(std::sin(0.7 * static_cast<double>(i)));
  EXPECT_NEAR(static_cast<double>(loud_onset_sample(x, 16000, -60, 15, 5)), 1000.0, 9.0);
  // A −50 dBFS precursor (10 dB above the −60 background) 0.5 ms before, separated by a 0.5 ms
  // gap: bridged (shorter than 1 ms); with a 20 ms gap: not part of the sound.
  auto y = x;
  for (std::size_t i = 500; i < 992; ++i) y[i] = db_to_amp(-47) * static_cast<float>(std::sin(0.7 * static_cast<double>(i)));
  EXPECT_LT(loud_onset_sample(y, 16000, -60, 15, 5, 0.0), 990u);  // the envelope smears the short gap
  auto z = x;
  for (std::size_t i = 500; i < 680; ++i) z[i] = db_to_amp(-47) * static_cast<float>(std::sin(0.7 * static_cast<double>(i)));
  EXPECT_NEAR(static_cast<double>(loud_onset_sample(z, 16000, -60, 15, 5)), 1000.0, 9.0);
  EXPECT_NEAR(static_cast<double>(loud_onset_sample(z, 16000, -60, 15, 5, 0.03)), 500.0, 9.0);
  // Never loud: returns the size; bad input throws.
  EXPECT_EQ(loud_onset_sample(std::vector<float>(800, 1e-4f), 16000, -60, 15, 5), 800u);
  EXPECT_THROW(loud_onset_sample({}, 16000, -60, 15), AudioError);
  EXPECT_THROW(loud_onset_sample(x, 0, -60, 15), AudioError);
  EXPECT_THROW(loud_onset_sample(x, 16000, -60, 15, 5, -1), AudioError);
}

TEST(OnsetDetector, RefractoryAndBadConfig) {
  auto s = scene(96000, 32000, 7);
  // A second burst 1 s later (inside the 2 s refractory time) is ignored; 2.5 s later it is not.
  auto t = noise(96000 + 40000, db_to_amp(-60), 8);
  for (std::size_t i = 0; i < 8000; ++i) t[32000 + i] += db_to_amp(-20) * std::sin(0.3f * i);
  for (std::size_t i = 0; i < 8000; ++i) t[48000 + i] += db_to_amp(-20) * std::sin(0.3f * i);
  for (std::size_t i = 0; i < 8000; ++i) t[32000 + 40000 + i] += db_to_amp(-20) * std::sin(0.3f * i);
  OnsetDetector d(OnsetConfig{});
  EXPECT_EQ(d.push(t).size(), 2u);
  OnsetConfig bad;
  bad.frame_s = 0;
  EXPECT_THROW(OnsetDetector{bad}, AudioError);
  bad = {};
  bad.threshold_dbfs = 5;
  EXPECT_THROW(OnsetDetector{bad}, AudioError);
  bad = {};
  bad.refine_window_s = 0.001;
  EXPECT_THROW(OnsetDetector{bad}, AudioError);
  bad = {};
  bad.emerge_db = -3;
  EXPECT_THROW(OnsetDetector{bad}, AudioError);
  EXPECT_THROW(apply_sensitivity(OnsetConfig{}, 1.5), AudioError);
  EXPECT_THROW(d.push(nullptr, 10), AudioError);
  // NaN samples are treated as silence, not propagated.
  std::vector<float> nan(1000, std::nanf(""));
  EXPECT_NO_THROW(d.push(nan));
}

TEST(SoundWatcher, LoudSoundThenCapturedClip) {
  const MicArray mics = MicArray::nao_default();
  WatcherConfig cfg;
  cfg.early_clips_s = {1.0, 1.5, 2.5, 3.0};  // the last two are the full clip's (post_onset_s 2.5)
  SoundWatcher w(cfg, mics);
  const std::size_t onset = 40000;
  auto mono = noise(16000 * 6, db_to_amp(-25), 11);
  for (std::size_t i = 0; i < onset; ++i) mono[i] = 0.0f;
  RenderOptions r;
  r.azimuth_deg = 70;
  r.noise_dbfs = -60;
  const AudioClip four = render_from_direction(mono, 16000, mics, r);
  std::vector<LoudSound> loud;
  std::vector<CapturedClip> clips;
  std::vector<RefinedDirection> refined;
  std::vector<std::size_t> clip_block_end;
  std::size_t loud_block_end = 0, refined_block_end = 0, clips_before_refined = 0;
  const double t_start = 100.0;
  for (std::size_t s = 0; s < four.frames(); s += 160) {
    AudioClip block;
    block.sample_rate = 16000;
    for (const auto& ch : four.channels) block.channels.emplace_back(ch.begin() + static_cast<long>(s), ch.begin() + static_cast<long>(std::min(s + 160, four.frames())));
    for (auto& e : w.push(t_start + s / 16000.0, block)) {
      if (auto* l = std::get_if<LoudSound>(&e)) loud.push_back(*l), loud_block_end = s + 160;
      if (auto* d = std::get_if<RefinedDirection>(&e)) {
        refined.push_back(*d);
        refined_block_end = s + 160;
        clips_before_refined = clips.size();
      }
      if (auto* c = std::get_if<CapturedClip>(&e)) {
        clips.push_back(std::move(*c));
        clip_block_end.push_back(s + 160);
      }
    }
  }
  ASSERT_EQ(loud.size(), 1u);
  EXPECT_NEAR(loud[0].t0_s, t_start + onset / 16000.0, 0.002);
  EXPECT_LT(azimuth_error_deg(loud[0].azimuth_deg, 70), 10.0);
  EXPECT_GT(loud[0].level_dbfs, -35);
  // Announced within 30 ms of the onset (data time, 10 ms blocks).
  EXPECT_LE(static_cast<double>(loud_block_end) - onset, 0.03 * 16000);
  // First the early clips (each early_clips_s point after the onset: the classifier can decide on
  // it), each as soon as its audio is in, with the announced direction; then the full clip.
  ASSERT_EQ(clips.size(), 3u);
  for (std::size_t k = 0; k < 2; ++k) {
    const CapturedClip& e = clips[k];
    const double after = cfg.early_clips_s[k];
    EXPECT_TRUE(e.early) << k;
    EXPECT_NEAR(e.t0_s, loud[0].t0_s, 1e-12);
    EXPECT_NEAR(e.clip.duration_s(), cfg.pre_roll_s + after, 1e-3) << k;
    EXPECT_NEAR(e.t0_s - e.clip_start_s, cfg.pre_roll_s, 1e-9);
    EXPECT_EQ(e.azimuth_deg, loud[0].azimuth_deg);
    EXPECT_LE(static_cast<double>(clip_block_end[k]) - onset, after * 16000 + 160) << k;
    EXPECT_GE(static_cast<double>(clip_block_end[k]) - onset, after * 16000) << k;
  }
  const CapturedClip& e = clips[1];
  const CapturedClip& c = clips[2];
  EXPECT_FALSE(c.early);
  EXPECT_GE(static_cast<double>(clip_block_end[2]) - onset, cfg.post_onset_s * 16000);
  // The early clip is the full clip's beginning.
  for (std::size_t i = 0; i < e.clip.frames(); i += 997) ASSERT_EQ(e.clip.channels[1][i], c.clip.channels[1][i]) << i;
  EXPECT_EQ(c.clip.channel_count(), 4u);
  EXPECT_NEAR(c.t0_s - c.clip_start_s, cfg.pre_roll_s, 1e-9);
  EXPECT_NEAR(c.clip.duration_s(), cfg.pre_roll_s + cfg.post_onset_s, 1e-3);
  EXPECT_LT(azimuth_error_deg(c.azimuth_deg, 70), 5.0);
  // The refined direction went out once, as soon as doa.window_s after the onset was in, before
  // any clip; it is the full clip's direction.
  ASSERT_EQ(refined.size(), 1u);
  EXPECT_EQ(refined[0].t0_s, loud[0].t0_s);
  EXPECT_EQ(clips_before_refined, 0u);
  EXPECT_GE(static_cast<double>(refined_block_end) - onset, cfg.doa.window_s * 16000);
  EXPECT_LE(static_cast<double>(refined_block_end) - onset, cfg.doa.window_s * 16000 + 160);
  EXPECT_EQ(refined[0].azimuth_deg, c.azimuth_deg);
  EXPECT_EQ(refined[0].confidence, c.confidence);
  EXPECT_GT(refined[0].confidence, 0);
  // The clip is the stream itself: its first sample is the stream sample at clip_start_s.
  const auto first = static_cast<std::size_t>(std::lround((c.clip_start_s - t_start) * 16000));
  EXPECT_EQ(c.clip.channels[2][0], four.channels[2][first]);

  // No early clips: the full clip only.
  cfg.early_clips_s.clear();
  SoundWatcher only_full(cfg, mics);
  int n_clips = 0;
  for (std::size_t s = 0; s < four.frames(); s += 1600) {
    AudioClip block;
    block.sample_rate = 16000;
    for (const auto& ch : four.channels) block.channels.emplace_back(ch.begin() + static_cast<long>(s), ch.begin() + static_cast<long>(std::min(s + 1600, four.frames())));
    for (auto& ev : only_full.push(t_start + s / 16000.0, block))
      if (auto* cc = std::get_if<CapturedClip>(&ev)) {
        EXPECT_FALSE(cc->early);
        ++n_clips;
      }
  }
  EXPECT_EQ(n_clips, 1);
  // Decision points must lie after the onset and increase.
  cfg.early_clips_s = {1.5, 1.0};
  EXPECT_THROW(SoundWatcher(cfg, mics), AudioError);
  cfg.early_clips_s = {0.0};
  EXPECT_THROW(SoundWatcher(cfg, mics), AudioError);
}

namespace {

// A background at −60 dBFS with 0.1 s bursts 10 dB louder at 1 s and 2 s (a talker's syllables)
// from `background_az`; a third burst at 3 s, and 25 ms into it a loud sound from `sound_az`.
struct BurstScene {
  static constexpr std::size_t plateau = 48000, sound = 48000 + 400;
  AudioClip four;
  std::vector<float> mono_mix;  // per-sample RMS over the mics, what the detector sees
};

BurstScene burst_scene(double background_az, double sound_az) {
  const MicArray mics = MicArray::nao_default();
  const std::size_t n = 16000 * 4;
  auto background = noise(n, db_to_amp(-60), 21);
  for (const std::size_t at : {16000UL, 32000UL, BurstScene::plateau}) {
    const auto burst = noise(1600, db_to_amp(-50), static_cast<unsigned>(at));
    for (std::size_t i = 0; i < burst.size(); ++i) background[at + i] += burst[i];
  }
  std::vector<float> loud(n, 0.0f);
  const auto b = noise(n - BurstScene::sound, db_to_amp(-25), 22);
  for (std::size_t i = BurstScene::sound; i < n; ++i) loud[i] = b[i - BurstScene::sound];
  RenderOptions rb, rs;
  rb.azimuth_deg = background_az;
  rs.azimuth_deg = sound_az;
  BurstScene out;
  out.four = render_from_direction(background, 16000, mics, rb);
  const AudioClip s = render_from_direction(loud, 16000, mics, rs);
  out.mono_mix.resize(n);
  for (std::size_t m = 0; m < 4; ++m)
    for (std::size_t i = 0; i < n; ++i) out.four.channels[m][i] += s.channels[m][i];
  for (std::size_t i = 0; i < n; ++i) {
    double p = 0;
    for (const auto& ch : out.four.channels) p += double(ch[i]) * ch[i];
    out.mono_mix[i] = static_cast<float>(std::sqrt(p / 4));
  }
  return out;
}

double first_loud_sound_t0(const AudioClip& four) {
  SoundWatcher w(WatcherConfig{}, MicArray::nao_default());
  for (const auto& ev : replay_through_watcher(w, four, 160).events)
    if (const auto* l = std::get_if<LoudSound>(&ev.event)) return l->t0_s;
  return -1;
}

}  // namespace

// The detector starts the sound at the burst it landed on (a plateau as loud as the
// background's own bursts) and reports the jump; a burst out of a quiet floor has none.
TEST(OnsetDetector, ReportsTheJumpFromABackgroundLikePlateau) {
  const BurstScene bursts = burst_scene(20, -60);
  OnsetDetector d(apply_sensitivity(OnsetConfig{}, 0.5));
  const auto found = d.push(bursts.mono_mix);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(static_cast<double>(found[0].sample), static_cast<double>(BurstScene::plateau), 16);
  EXPECT_NEAR(static_cast<double>(found[0].jump_sample), static_cast<double>(BurstScene::sound), 16);
  OnsetDetector quiet(apply_sensitivity(OnsetConfig{}, 0.5));
  const auto clean = quiet.push(scene(64000, 48000, 3));
  ASSERT_EQ(clean.size(), 1u);
  EXPECT_EQ(clean[0].jump_sample, 0u);
}

// The watcher moves the onset to the jump only when the plateau comes from elsewhere.
TEST(SoundWatcher, OnsetSkipsABurstFromAnotherDirection) {
  EXPECT_NEAR(first_loud_sound_t0(burst_scene(20, -60).four), BurstScene::sound / 16000.0, 0.001);
  EXPECT_NEAR(first_loud_sound_t0(burst_scene(20, 20).four), BurstScene::plateau / 16000.0, 0.001);
}

namespace {

// The first LoudSound of `four` pushed in blocks of `block` frames (10 ms unless told), and the
// audio after the onset it waited for.
struct FirstLoudSound {
  LoudSound sound;
  double waited_s = -1;  // end of the block that announced it, after `onset`
};
FirstLoudSound first_loud_sound(const AudioClip& four, const WatcherConfig& cfg, std::size_t onset, std::size_t block_frames = 160) {
  SoundWatcher w(cfg, MicArray::nao_default());
  for (std::size_t s = 0; s < four.frames(); s += block_frames) {
    const std::size_t end = std::min(s + block_frames, four.frames());
    AudioClip block;
    block.sample_rate = 16000;
    for (const auto& ch : four.channels) block.channels.emplace_back(ch.begin() + static_cast<long>(s), ch.begin() + static_cast<long>(end));
    for (auto& e : w.push(s / 16000.0, block))
      if (auto* l = std::get_if<LoudSound>(&e)) return {*l, (static_cast<double>(end) - static_cast<double>(onset)) / 16000.0};
  }
  return {};
}

// The knock of the test below: 20 ms of a knuckle's 90 Hz thump (below the DOA's 200 Hz band: its
// front cannot be told from its back) and then the click, from 40° in a reverberant room.
RenderOptions reverberant_room_at_40deg() {
  RenderOptions r;
  r.azimuth_deg = 40;
  r.rt60_s = 0.35;
  r.noise_dbfs = -60;
  return r;
}
AudioClip knock_from_40deg(std::size_t onset, std::size_t n) {
  std::vector<float> knock(n, 0.f);
  const auto click = noise(n, db_to_amp(-22), 31);
  for (std::size_t i = onset; i < onset + 320; ++i) knock[i] = db_to_amp(-15) * static_cast<float>(std::sin(2 * std::numbers::pi * 90 * double(i - onset) / 16000));
  for (std::size_t i = onset + 320; i < onset + 1600; ++i) knock[i] = click[i] * static_cast<float>(std::exp(-double(i - onset - 320) / 300.0));
  return render_from_direction(knock, 16000, MicArray::nao_default(), reverberant_room_at_40deg());
}

}  // namespace

// A knock: 20 ms of a knuckle's 90 Hz thump (below the DOA's 200 Hz band: its front cannot be told
// from its back) and then the click, from 40° in a reverberant room. The first direction waits for
// the click, at most doa_early_max_window_s; a sound that is clear from its start does not wait.
TEST(SoundWatcher, TheFirstDirectionWaitsWhileFrontAndBackCannotBeTold) {
  const MicArray mics = MicArray::nao_default();
  const std::size_t onset = 16000, n = 16000 * 2;
  const AudioClip four = knock_from_40deg(onset, n);

  WatcherConfig cfg;
  const auto waited = first_loud_sound(four, cfg, onset);
  EXPECT_NEAR(waited.sound.t0_s, onset / 16000.0, 0.003) << "the onset time is the thump's, however long the direction waited";
  EXPECT_GT(waited.waited_s, cfg.doa_early_window_s + 0.01) << "it waited past the first window";
  EXPECT_LE(waited.waited_s, cfg.doa_early_max_window_s + 0.01) << "but no longer than the longest";
  EXPECT_LT(azimuth_error_deg(waited.sound.azimuth_deg, 40), 15.0) << waited.sound.azimuth_deg;

  WatcherConfig hasty = cfg;
  hasty.doa_early_min_front_back = 0;  // never wait: the first 15 ms decide
  const auto at_once = first_loud_sound(four, hasty, onset);
  EXPECT_LE(at_once.waited_s, cfg.doa_early_window_s + 0.01);

  // Broadband from its first sample: announced on the first window, as before.
  const AudioClip clear = render_from_direction(scene(n, onset, 41), 16000, mics, reverberant_room_at_40deg());
  const auto clear_first = first_loud_sound(clear, cfg, onset);
  EXPECT_LE(clear_first.waited_s, cfg.doa_early_window_s + 0.01);
  EXPECT_LT(azimuth_error_deg(clear_first.sound.azimuth_deg, 40), 15.0) << clear_first.sound.azimuth_deg;

  cfg.doa_early_max_window_s = 0.01;  // shorter than the first window
  EXPECT_THROW(SoundWatcher(cfg, mics), AudioError);
  cfg.doa_early_max_window_s = 0.05;
  cfg.doa_early_min_front_back = 1.5;
  EXPECT_THROW(SoundWatcher(cfg, mics), AudioError);
}

// While it waits, the direction is found again on audio that ends at fixed times after the onset,
// not wherever a block happens to end: the same knock heard in 10 ms, 7 ms or 32 ms blocks, or
// with its onset in another place within a block, gets the same first direction. (Before, the
// retry used all the audio there was, so the robot's first turn depended on the block clock.)
TEST(SoundWatcher, TheWaitedDirectionDoesNotDependOnHowTheAudioIsCutIntoBlocks) {
  const std::size_t onset = 16000, n = 16000 * 2;
  const AudioClip four = knock_from_40deg(onset, n);
  const WatcherConfig cfg;
  const auto reference = first_loud_sound(four, cfg, onset, 160);
  ASSERT_GT(reference.waited_s, cfg.doa_early_window_s + 0.005) << "the knock's first direction waited";
  for (const std::size_t block : {112u, 512u, 173u, 1000u}) {
    const auto other = first_loud_sound(four, cfg, onset, block);
    EXPECT_EQ(other.sound.t0_s, reference.sound.t0_s) << block;
    EXPECT_EQ(other.sound.azimuth_deg, reference.sound.azimuth_deg) << block << "-frame blocks";
    EXPECT_EQ(other.sound.confidence, reference.sound.confidence) << block;
  }
}

TEST(SoundWatcher, BadBlocksAndGaps) {
  SoundWatcher w(WatcherConfig{}, MicArray::nao_default());
  AudioClip two;
  two.channels.assign(2, std::vector<float>(160, 0.0f));
  EXPECT_THROW(w.push(0.0, two), AudioError);
  AudioClip four;
  four.channels.assign(4, std::vector<float>(160, 0.0f));
  four.sample_rate = 48000;
  EXPECT_THROW(w.push(0.0, four), AudioError);
  four.sample_rate = 16000;
  four.channels[3].pop_back();
  EXPECT_THROW(w.push(0.0, four), AudioError);
  four.channels[3].push_back(0.0f);
  EXPECT_THROW(w.push(std::nan(""), four), AudioError);
  EXPECT_NO_THROW(w.push(0.0, four));
  EXPECT_NO_THROW(w.push(5.0, four));  // a gap restarts the stream instead of misaligning it
  EXPECT_THROW(w.set_sensitivity(2.0), AudioError);
  w.set_sensitivity(0.8);
  EXPECT_DOUBLE_EQ(w.sensitivity(), 0.8);
  WatcherConfig bad;
  bad.post_onset_s = 0;
  EXPECT_THROW(SoundWatcher(bad, MicArray::nao_default()), AudioError);
}

TEST(AudioSettings, FromJson) {
  nlohmann::json j = {{"sensitivity", 0.7}, {"mic_positions", {{"front", {0.05, 0.0, 0.07}}}}, {"doa", {{"window_s", 0.1}}}};
  const AudioSettings s = audio_settings_from_json(j);
  EXPECT_DOUBLE_EQ(s.watcher.sensitivity, 0.7);
  EXPECT_DOUBLE_EQ(s.mics.positions[kMicFront].x(), 0.05);
  EXPECT_DOUBLE_EQ(s.mics.positions[kMicRear].x(), -0.046);
  EXPECT_DOUBLE_EQ(s.watcher.doa.window_s, 0.1);
  EXPECT_THROW(audio_settings_from_json({{"sensitivity", "high"}}), AudioError);
  EXPECT_THROW(audio_settings_from_json({{"mic_positions", {{"left", {1, 2}}}}}), AudioError);
  EXPECT_THROW(audio_settings_from_json({{"post_onset_s", -1}}), AudioError);
  EXPECT_THROW(audio_settings_from_json(nlohmann::json::array()), AudioError);
}
