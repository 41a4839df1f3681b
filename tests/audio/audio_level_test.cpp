// The live level meter against an independent computation: per-channel RMS and peak dBFS of
// sines with known amplitudes (RMS = A/√2, peak = A), window count and timing from the sample
// clock whatever the block size, silence at the floor, and refused mismatched blocks.
#include "core/audio/audio_level.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace startle::audio;

namespace {

AudioClip sines(int rate, std::size_t frames, std::size_t offset, const std::vector<double>& amplitudes) {
  AudioClip c;
  c.sample_rate = rate;
  for (double a : amplitudes) {
    std::vector<float> ch(frames);
    for (std::size_t i = 0; i < frames; ++i)
      ch[i] = static_cast<float>(a * std::sin(2 * M_PI * 1000.0 * static_cast<double>(i + offset) / rate));
    c.channels.push_back(std::move(ch));
  }
  return c;
}

}  // namespace

TEST(AudioLevel, RmsAndPeakOfSinesPerChannel) {
  const std::vector<double> amps = {1.0, 0.5, 0.1, 0.0};
  for (std::size_t block : {160u, 1000u, 7u}) {  // window boundaries inside and across blocks
    AudioLevelMeter m(16000, 10);
    ASSERT_EQ(m.window_frames(), 1600u);
    std::vector<AudioLevel> out;
    for (std::size_t at = 0; at < 16000; at += block) {
      const std::size_t n = std::min(block, 16000 - at);
      auto got = m.push(2.0 + static_cast<double>(at) / 16000, sines(16000, n, at, amps));
      out.insert(out.end(), got.begin(), got.end());
    }
    ASSERT_EQ(out.size(), 10u) << "block " << block;
    for (std::size_t w = 0; w < out.size(); ++w) {
      EXPECT_NEAR(out[w].t_s, 2.0 + 0.1 * static_cast<double>(w), 1e-9);
      EXPECT_NEAR(out[w].duration_s, 0.1, 1e-12);
      ASSERT_EQ(out[w].rms_dbfs.size(), 4u);
      for (std::size_t c = 0; c < 3; ++c) {
        // 100 whole periods of 1 kHz per window: RMS exactly A/√2; a sample lands on each crest.
        EXPECT_NEAR(out[w].rms_dbfs[c], 20 * std::log10(amps[c] / std::sqrt(2.0)), 1e-3) << c;
        EXPECT_NEAR(out[w].peak_dbfs[c], 20 * std::log10(amps[c]), 1e-4) << c;
      }
      EXPECT_EQ(out[w].rms_dbfs[3], AudioLevelMeter::kFloorDbfs);
      EXPECT_EQ(out[w].peak_dbfs[3], AudioLevelMeter::kFloorDbfs);
    }
  }
}

TEST(AudioLevel, AWindowIsOnlyReportedWhenFull) {
  AudioLevelMeter m(16000, 10);
  EXPECT_TRUE(m.push(0, sines(16000, 1599, 0, {0.5})).empty());
  const auto got = m.push(0.1, sines(16000, 1, 1599, {0.5}));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_NEAR(got[0].t_s, 0.0, 1e-12);
}

TEST(AudioLevel, RefusesBadParametersAndMismatchedBlocks) {
  EXPECT_THROW(AudioLevelMeter(0, 10), std::invalid_argument);
  EXPECT_THROW(AudioLevelMeter(16000, 0), std::invalid_argument);
  AudioLevelMeter m(16000, 10);
  EXPECT_THROW(m.push(0, sines(8000, 100, 0, {0.5})), AudioError);
  AudioClip ragged = sines(16000, 100, 0, {0.5, 0.5});
  ragged.channels[1].pop_back();
  EXPECT_THROW(m.push(0, ragged), AudioError);
  EXPECT_DOUBLE_EQ(to_dbfs(1.0), 0.0);
  EXPECT_DOUBLE_EQ(to_dbfs(0.0), AudioLevelMeter::kFloorDbfs);
}
