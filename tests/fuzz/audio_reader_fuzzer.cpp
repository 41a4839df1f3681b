// audio_reader: the input is an uploaded sound file (POST /api/trigger), read from memory as
// the trigger path reads it: audio::decode_upload with the default UploadLimits (header checks
// before decoding: rate, channels, duration, a data size that fits the bytes), and, for the
// same bytes, the general reader audio::decode_audio (core/audio/audio_io.cpp: libsndfile
// virtual IO, WAV/FLAC/OGG/anything libsndfile detects). A decoded clip then goes where a
// trigger takes it: mono mix, resampling to the pipeline rate, and a WAV round trip.
//
// Why: it is the one binary parser on the request path, and it runs C code (libsndfile, with
// Debian's FLAC/Vorbis/Opus decoders) on attacker-chosen headers: lying frame counts, channel
// counts and sample rates must end in an AudioError, never in a huge allocation or a crash.
// AudioError is the documented refusal; any other exception, a crash, a sanitizer report, a
// decoded clip that breaks the clip invariants or does not survive the WAV round trip, or an
// upload accepted beyond its limits (or that decode_audio refuses) is a finding.
#include <cmath>
#include <cstdint>
#include <string>

#include "core/audio/audio_error.hpp"
#include "core/audio/audio_io.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using startle::audio::AudioClip;
using startle::audio::AudioError;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::quiet_logs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const startle::audio::UploadLimits limits;
  bool upload_ok = false;
  try {
    const AudioClip up = startle::audio::decode_upload(bytes, limits);
    upload_ok = true;
    if (up.frames() == 0 || up.sample_rate < limits.min_sample_rate || up.sample_rate > limits.max_sample_rate ||
        up.duration_s() > limits.max_seconds + 1e-9)
      startle::fuzz::finding("decode_upload accepted a sound outside its limits");
  } catch (const AudioError&) {
  }
  AudioClip clip;
  try {
    clip = startle::audio::decode_audio(bytes);
  } catch (const AudioError& e) {
    if (upload_ok) startle::fuzz::finding("decode_upload accepts a file decode_audio refuses", e.what());
    return 0;
  }
  try {
    startle::audio::check_clip(clip, "decoded clip");
  } catch (const AudioError& e) {
    startle::fuzz::finding("decode_audio returned an invalid clip", e.what());
  }
  if (clip.frames() == 0 || clip.channel_count() > static_cast<std::size_t>(startle::audio::kMaxChannels) ||
      clip.sample_rate > startle::audio::kMaxSampleRate)
    startle::fuzz::finding("decode_audio returned a clip outside its documented limits");
  for (const auto& ch : clip.channels)
    for (float v : ch)
      if (!(v >= -1.0f && v <= 1.0f)) startle::fuzz::finding("decoded sample outside [-1, 1]");

  // The trigger path: one channel at the pipeline rate. Bounded so one input stays fast (a
  // band-limited resampler costs a few hundred operations per sample).
  const double out_frames = static_cast<double>(clip.frames()) * 16000.0 / clip.sample_rate;
  if (clip.frames() <= 8192 && out_frames <= 8192) {
    AudioClip mono;
    mono.sample_rate = clip.sample_rate;
    mono.channels.push_back(clip.mono());
    try {
      const AudioClip r = startle::audio::resample(mono, 16000);
      if (r.channel_count() != 1) startle::fuzz::finding("resample changed the channel count");
    } catch (const AudioError&) {
      // e.g. a rate libsamplerate cannot convert from (ratio beyond 1/256..256)
    }
  }
  if (clip.frames() * clip.channel_count() <= (1u << 16)) {
    const std::string wav = startle::audio::encode_wav(clip);
    const AudioClip back = startle::audio::decode_audio(wav);  // must not throw: we wrote it
    if (back.frames() != clip.frames() || back.channel_count() != clip.channel_count() ||
        back.sample_rate != clip.sample_rate)
      startle::fuzz::finding("a decoded clip does not survive encode_wav/decode_audio");
  }
  return 0;
}
