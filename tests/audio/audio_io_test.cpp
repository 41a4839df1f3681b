#include "core/audio/audio_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <numbers>
#include <random>

#include "tests/support/test_env.hpp"

using namespace startle::audio;
namespace fs = std::filesystem;

namespace {

AudioClip sine_clip(int rate, int channels, double seconds, double hz) {
  AudioClip c;
  c.sample_rate = rate;
  const auto n = static_cast<std::size_t>(seconds * rate);
  for (int ch = 0; ch < channels; ++ch) {
    std::vector<float> v(n);
    for (std::size_t i = 0; i < n; ++i)
      v[i] = static_cast<float>(0.5 * std::sin(2 * std::numbers::pi * hz * i / rate + ch));
    c.channels.push_back(std::move(v));
  }
  return c;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write_bytes(const fs::path& p, const std::string& b) { std::ofstream(p, std::ios::binary) << b; }

void put_u32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xFF);
}
void put_u16(std::string& s, std::size_t at, std::uint16_t v) {
  s[at] = static_cast<char>(v & 0xFF);
  s[at + 1] = static_cast<char>(v >> 8);
}

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(double(a[i]) - b[i]));
  return m;
}

}  // namespace

TEST(AudioClip, MonoAndDuration) {
  AudioClip c;
  c.sample_rate = 8000;
  c.channels = {{1.0f, 0.0f, -1.0f, 0.5f}, {0.0f, 0.0f, 1.0f, 0.5f}};
  EXPECT_EQ(c.frames(), 4u);
  EXPECT_EQ(c.channel_count(), 2u);
  EXPECT_DOUBLE_EQ(c.duration_s(), 4.0 / 8000);
  EXPECT_EQ(c.mono(), (std::vector<float>{0.5f, 0.0f, 0.0f, 0.5f}));
  AudioClip bad = c;
  bad.channels[1].pop_back();
  EXPECT_THROW(check_clip(bad, "x"), AudioError);
  EXPECT_THROW(check_clip(AudioClip{}, "x"), AudioError);
}

TEST(AudioIo, WavRoundTripFormats) {
  auto dir = startle::test::scratch_dir("audio-io-wav");
  const AudioClip clip = sine_clip(48000, 4, 0.25, 440);
  write_wav(dir / "f.wav", clip, SampleFormat::float32);
  AudioClip f = read_audio(dir / "f.wav");
  ASSERT_EQ(f.channel_count(), 4u);
  ASSERT_EQ(f.frames(), clip.frames());
  EXPECT_EQ(f.sample_rate, 48000);
  for (int c = 0; c < 4; ++c) EXPECT_LT(max_abs_diff(f.channels[c], clip.channels[c]), 1e-7);
  write_wav(dir / "i.wav", clip);
  AudioClip i = read_audio(dir / "i.wav");
  for (int c = 0; c < 4; ++c) EXPECT_LT(max_abs_diff(i.channels[c], clip.channels[c]), 1.0 / 32768 + 1e-6);
  write_wav(dir / "i24.wav", clip, SampleFormat::pcm24);
  EXPECT_LT(max_abs_diff(read_audio(dir / "i24.wav").channels[2], clip.channels[2]), 1e-6);
}

TEST(AudioIo, FlacOggAndMemory) {
  auto dir = startle::test::scratch_dir("audio-io-flac");
  const AudioClip clip = sine_clip(16000, 2, 0.5, 1000);
  write_audio(dir / "a.flac", clip);
  AudioClip fl = read_audio(dir / "a.flac");
  ASSERT_EQ(fl.frames(), clip.frames());
  EXPECT_LT(max_abs_diff(fl.channels[1], clip.channels[1]), 1.0 / 32768 + 1e-6);
  // The same file decoded from memory gives the same samples.
  AudioClip mem = decode_audio(read_bytes(dir / "a.flac"));
  EXPECT_EQ(mem.channels, fl.channels);

  write_audio(dir / "a.ogg", clip);
  AudioClip og = read_audio(dir / "a.ogg");
  ASSERT_EQ(og.channel_count(), 2u);
  ASSERT_NEAR(static_cast<double>(og.frames()), static_cast<double>(clip.frames()), 2000);
  // Lossy: compare energy instead of samples.
  double e_in = 0, e_out = 0;
  for (std::size_t k = 2000; k < 6000; ++k) {
    e_in += clip.channels[0][k] * clip.channels[0][k];
    e_out += og.channels[0][k] * og.channels[0][k];
  }
  EXPECT_NEAR(e_out / e_in, 1.0, 0.1);

  const std::string wav = encode_wav(clip);
  AudioClip w = decode_audio(wav);
  EXPECT_EQ(w.sample_rate, 16000);
  EXPECT_LT(max_abs_diff(w.channels[0], clip.channels[0]), 1.0 / 32768 + 1e-6);
  EXPECT_THROW(write_audio(dir / "a.mp4", clip), AudioError);
}

TEST(AudioIo, BadFilesGiveClearErrors) {
  auto dir = startle::test::scratch_dir("audio-io-bad");
  EXPECT_THROW(read_audio(dir / "missing.wav"), AudioError);
  write_bytes(dir / "empty.wav", "");
  EXPECT_THROW(read_audio(dir / "empty.wav"), AudioError);
  EXPECT_THROW(decode_audio(""), AudioError);
  std::mt19937 rng(3);
  std::string junk(4096, '\0');
  for (auto& ch : junk) ch = static_cast<char>(rng());
  write_bytes(dir / "junk.wav", junk);
  EXPECT_THROW(read_audio(dir / "junk.wav"), AudioError);
  EXPECT_THROW(decode_audio(junk), AudioError);
  EXPECT_THROW(read_audio(dir), AudioError);  // a directory

  const std::string good = encode_wav(sine_clip(16000, 1, 0.1, 300));
  ASSERT_GT(good.size(), 44u);
  // Every truncation either decodes fewer frames or throws; never crashes.
  for (std::size_t cut = 0; cut < good.size(); cut += 97) {
    try {
      AudioClip c = decode_audio(good.substr(0, cut));
      EXPECT_LE(c.frames(), 1600u);
      EXPECT_GT(c.frames(), 0u);
    } catch (const AudioError& e) {
      EXPECT_FALSE(std::string(e.what()).empty());
    }
  }
  // Header with zero channels.
  std::string zero_ch = good;
  put_u16(zero_ch, 22, 0);
  EXPECT_THROW(decode_audio(zero_ch), AudioError);
  // Header claiming ~10^9 frames: no huge allocation, either the real frames or an error.
  std::string huge = good;
  put_u32(huge, 40, 0xFFFFFF00u);
  put_u32(huge, 4, 0xFFFFFF00u);
  try {
    AudioClip c = decode_audio(huge);
    EXPECT_LE(c.frames(), 1600u);
  } catch (const AudioError&) {
  }
  // Absurd sample rate.
  std::string rate = good;
  put_u32(rate, 24, 2000000000u);
  EXPECT_THROW(decode_audio(rate), AudioError);
  // FLAC truncated in the middle.
  write_audio(dir / "t.flac", sine_clip(16000, 1, 1.0, 300));
  const std::string flac = read_bytes(dir / "t.flac");
  for (std::size_t cut : {std::size_t{4}, std::size_t{40}, flac.size() / 2}) {
    try {
      AudioClip c = decode_audio(flac.substr(0, cut));
      EXPECT_LE(c.frames(), 16000u);
    } catch (const AudioError&) {
    }
  }
}

TEST(AudioIo, WriteRejectsBadClips) {
  auto dir = startle::test::scratch_dir("audio-io-badwrite");
  AudioClip none;
  EXPECT_THROW(write_wav(dir / "x.wav", none), AudioError);
  AudioClip ragged;
  ragged.channels = {{0.1f, 0.2f}, {0.1f}};
  EXPECT_THROW(write_wav(dir / "x.wav", ragged), AudioError);
  EXPECT_THROW(encode_wav(ragged), AudioError);
  AudioClip ok = sine_clip(16000, 1, 0.01, 100);
  EXPECT_THROW(write_wav(dir / "no-such-dir" / "x.wav", ok), AudioError);
}

TEST(AudioIo, ResampleKeepsFrequencyAndLength) {
  const AudioClip in = sine_clip(48000, 2, 0.5, 1000);
  const AudioClip out = resample(in, 16000);
  EXPECT_EQ(out.sample_rate, 16000);
  ASSERT_EQ(out.frames(), 8000u);
  // Compare with the analytic sine sampled at the new rate (away from the edges).
  double err = 0;
  for (std::size_t i = 200; i < 7800; ++i) {
    const double expect = 0.5 * std::sin(2 * std::numbers::pi * 1000 * i / 16000.0 + 1);
    err = std::max(err, std::abs(out.channels[1][i] - expect));
  }
  EXPECT_LT(err, 0.01);
  // A tone above the new Nyquist is removed, not aliased.
  const AudioClip high = resample(sine_clip(48000, 1, 0.5, 12000), 16000);
  double e = 0;
  for (std::size_t i = 200; i < 7800; ++i) e += high.channels[0][i] * high.channels[0][i];
  EXPECT_LT(e / 7600, 1e-4);
  EXPECT_EQ(resample(in, 48000).channels, in.channels);
  EXPECT_THROW(resample(in, 0), AudioError);
  EXPECT_THROW(resample(in, 48000 * 1000), AudioError);
  EXPECT_THROW(resample(AudioClip{}, 16000), AudioError);
}

TEST(AudioIo, ReadResampledMono) {
  auto dir = startle::test::scratch_dir("audio-io-resampled");
  write_wav(dir / "s.wav", sine_clip(44100, 3, 0.2, 500));
  AudioClip m = read_audio_resampled(dir / "s.wav", 16000, true);
  EXPECT_EQ(m.channel_count(), 1u);
  EXPECT_EQ(m.sample_rate, 16000);
  EXPECT_EQ(m.frames(), 3200u);
  EXPECT_EQ(read_audio_resampled(dir / "s.wav", 16000, false).channel_count(), 3u);
}

TEST(AudioIo, ReadsSharedClipsWhenPresent) {
  const fs::path dir = startle::test::data_dir() / "sounds";
  STARTLE_REQUIRE_PATH(dir / "metadata.csv");
  AudioClip c = read_audio(dir / "_background" / "noise_6.flac");
  EXPECT_EQ(c.sample_rate, 16000);
  EXPECT_EQ(c.channel_count(), 1u);
  EXPECT_NEAR(c.duration_s(), 5.0, 0.01);
}
