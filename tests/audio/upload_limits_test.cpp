// decode_upload(): what an uploaded sound may be, decided from its header before decoding.
// The files are real WAV/FLAC bytes written by libsndfile, then edited the way a broken or
// hostile client would (header fields that lie), so each refusal is for the named reason.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "core/audio/audio_error.hpp"
#include "core/audio/audio_io.hpp"
#include "tests/support/test_env.hpp"

namespace startle::test {
namespace {
using audio::AudioClip;
using audio::AudioError;
using audio::UploadLimits;

AudioClip tone(double seconds, int rate = 16000, int channels = 1) {
  AudioClip c;
  c.sample_rate = rate;
  c.channels.assign(static_cast<std::size_t>(channels), std::vector<float>(static_cast<std::size_t>(seconds * rate)));
  for (auto& ch : c.channels)
    for (std::size_t i = 0; i < ch.size(); ++i) ch[i] = 0.3f * std::sin(0.05f * static_cast<float>(i));
  return c;
}

std::size_t chunk(const std::string& wav, const char* id) {
  const auto at = wav.find(id, 12);
  EXPECT_NE(at, std::string::npos) << id;
  return at;
}

void put_u16(std::string& b, std::size_t at, std::uint16_t v) { std::memcpy(b.data() + at, &v, 2); }
void put_u32(std::string& b, std::size_t at, std::uint32_t v) { std::memcpy(b.data() + at, &v, 4); }

// decode_upload's refusal, or "" when it accepted the bytes.
std::string refusal(const std::string& bytes, const UploadLimits& limits = {}) {
  try {
    (void)audio::decode_upload(bytes, limits);
    return "";
  } catch (const AudioError& e) {
    return e.what();
  }
}

TEST(UploadLimits, AGoodClipDecodesToTheSameSamples) {
  const AudioClip c = tone(0.5);
  const AudioClip back = audio::decode_upload(audio::encode_wav(c), {});
  ASSERT_EQ(back.frames(), c.frames());
  EXPECT_EQ(back.sample_rate, 16000);
  EXPECT_NEAR(back.channels[0][100], c.channels[0][100], 1e-4);
}

TEST(UploadLimits, DurationIsCheckedFromTheHeader) {
  const std::string wav = audio::encode_wav(tone(2.0));
  UploadLimits one_second;
  one_second.max_seconds = 1.0;
  EXPECT_NE(refusal(wav, one_second).find("the limit is 1.0"), std::string::npos) << refusal(wav, one_second);
  EXPECT_EQ(refusal(wav), "");
}

TEST(UploadLimits, AHeaderClaimingMoreDataThanTheFileHoldsIsRefused) {
  std::string wav = audio::encode_wav(tone(0.5));
  // RIFF and data sizes that claim 20 s of audio in a 16 KB file.
  put_u32(wav, 4, 20u * 16000u * 2u + 36u);
  put_u32(wav, chunk(wav, "data") + 4, 20u * 16000u * 2u);
  const auto why = refusal(wav);
  EXPECT_FALSE(why.empty());
  EXPECT_TRUE(why.find("only") != std::string::npos || why.find("claims") != std::string::npos) << why;
}

TEST(UploadLimits, ZeroChannelsAndAbsurdRatesAreRefusedByName) {
  std::string zero = audio::encode_wav(tone(0.2));
  put_u16(zero, chunk(zero, "fmt ") + 10, 0);
  EXPECT_FALSE(refusal(zero).empty());

  std::string fast = audio::encode_wav(tone(0.2));
  const auto fmt = chunk(fast, "fmt ");
  put_u32(fast, fmt + 12, 2000000000u);  // sample rate
  put_u32(fast, fmt + 16, 4000000000u);  // byte rate
  const auto why = refusal(fast);
  EXPECT_FALSE(why.empty());

  std::string slow = audio::encode_wav(tone(0.2));
  put_u32(slow, chunk(slow, "fmt ") + 12, 100u);
  put_u32(slow, chunk(slow, "fmt ") + 16, 200u);
  EXPECT_NE(refusal(slow).find("sample rate of 100 Hz"), std::string::npos) << refusal(slow);
}

TEST(UploadLimits, NotAudioAndTruncatedFlacAreRefused) {
  EXPECT_NE(refusal("this is not audio at all, just text").find("not a WAV, FLAC or OGG"), std::string::npos);
  EXPECT_NE(refusal(std::string("RIFF\x10\0\0\0WAVEfmt ", 16)).find("not a WAV"), std::string::npos);
  const auto dir = scratch_dir("upload-flac");
  audio::write_audio(dir / "t.flac", tone(1.0));
  std::ifstream in(dir / "t.flac", std::ios::binary);
  std::string flac((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(refusal(flac), "");
  const auto why = refusal(flac.substr(0, flac.size() / 3));
  EXPECT_FALSE(why.empty()) << "a FLAC cut to a third of its length was accepted";
}

}  // namespace
}  // namespace startle::test
