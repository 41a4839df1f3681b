// Reading and writing audio files (WAV/FLAC/OGG through libsndfile, from disk or memory) and
// resampling to the pipeline rate (libsamplerate). Bad input always ends in an AudioError.
#pragma once
#include <cstddef>
#include <filesystem>
#include <string>

#include "core/audio/audio_clip.hpp"

namespace startle::audio {

// Limits that protect against absurd headers: nothing larger is ever allocated.
inline constexpr int kMaxChannels = 64;
inline constexpr int kMaxSampleRate = 768000;
inline constexpr std::size_t kMaxTotalSamples = std::size_t{1} << 27;  // 128 Mi samples = 512 MB of float

enum class SampleFormat { pcm16, pcm24, float32 };

AudioClip read_audio(const std::filesystem::path& path);
// The same, from the bytes of a file (e.g. an HTTP upload or a WebSocket message).
AudioClip decode_audio(const std::string& bytes);

// What an uploaded sound may be. Checked from the file's header before decoding, so a file
// that claims an hour of audio costs nothing; a header that lies (more frames than the bytes
// hold, or fewer than decode) is refused too.
struct UploadLimits {
  double max_seconds = 30;
  int min_sample_rate = 4000;
  int max_sample_rate = 192000;
};
// decode_audio for untrusted uploads: an AudioError names what is wrong with the file.
AudioClip decode_upload(const std::string& bytes, const UploadLimits& limits);

void write_wav(const std::filesystem::path& path, const AudioClip& clip, SampleFormat format = SampleFormat::pcm16);
// Container chosen by extension: .wav, .flac (16-bit), .ogg (Vorbis).
void write_audio(const std::filesystem::path& path, const AudioClip& clip);
// A WAV file as bytes (for sending a clip to the browser).
std::string encode_wav(const AudioClip& clip, SampleFormat format = SampleFormat::pcm16);

// Band-limited sample-rate conversion (libsamplerate, sinc medium quality). Same rate: a copy.
AudioClip resample(const AudioClip& clip, int target_rate);
AudioClip read_audio_resampled(const std::filesystem::path& path, int rate, bool mono);

}  // namespace startle::audio
