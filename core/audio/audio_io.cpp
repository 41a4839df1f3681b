#include "core/audio/audio_io.hpp"

#include <samplerate.h>
#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>

namespace startle::audio {
namespace {

struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};
using SndfilePtr = std::unique_ptr<SNDFILE, SndfileCloser>;

// libsndfile virtual IO over a byte string (read) or a growing buffer (write).
struct MemoryFile {
  std::string data;
  sf_count_t pos = 0;
};

sf_count_t mem_length(void* user) { return static_cast<sf_count_t>(static_cast<MemoryFile*>(user)->data.size()); }
sf_count_t mem_seek(sf_count_t offset, int whence, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->pos : static_cast<sf_count_t>(m->data.size());
  const sf_count_t target = base + offset;
  if (target < 0) return -1;
  m->pos = target;
  return m->pos;
}
sf_count_t mem_read(void* ptr, sf_count_t count, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  const auto size = static_cast<sf_count_t>(m->data.size());
  if (count <= 0 || m->pos >= size) return 0;
  const sf_count_t n = std::min(count, size - m->pos);
  std::memcpy(ptr, m->data.data() + m->pos, static_cast<std::size_t>(n));
  m->pos += n;
  return n;
}
sf_count_t mem_write(const void* ptr, sf_count_t count, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  if (count <= 0) return 0;
  const auto end = static_cast<std::size_t>(m->pos + count);
  if (end > m->data.size()) m->data.resize(end);
  std::memcpy(m->data.data() + m->pos, ptr, static_cast<std::size_t>(count));
  m->pos += count;
  return count;
}
sf_count_t mem_tell(void* user) { return static_cast<MemoryFile*>(user)->pos; }

SF_VIRTUAL_IO memory_io() { return SF_VIRTUAL_IO{mem_length, mem_seek, mem_read, mem_write, mem_tell}; }

// Reads every frame in chunks, so a lying header (10^9 frames) never drives an allocation.
AudioClip read_all(SNDFILE* file, const SF_INFO& info, const std::string& origin,
                   std::size_t max_frames = std::numeric_limits<std::size_t>::max()) {
  if (info.channels <= 0 || info.channels > kMaxChannels)
    throw AudioError(origin + ": unsupported channel count " + std::to_string(info.channels));
  if (info.samplerate <= 0 || info.samplerate > kMaxSampleRate)
    throw AudioError(origin + ": unsupported sample rate " + std::to_string(info.samplerate));
  const auto n_ch = static_cast<std::size_t>(info.channels);
  AudioClip clip;
  clip.sample_rate = info.samplerate;
  clip.channels.assign(n_ch, {});
  // Float reads of integer files are scaled to [-1, 1]; float files are clipped below.
  sf_command(file, SFC_SET_NORM_FLOAT, nullptr, SF_TRUE);
  constexpr sf_count_t kChunkFrames = 16384;
  std::vector<float> chunk(static_cast<std::size_t>(kChunkFrames) * n_ch);
  std::size_t total = 0;
  for (;;) {
    const sf_count_t got = sf_readf_float(file, chunk.data(), kChunkFrames);
    if (got < 0) throw AudioError(origin + ": read failed: " + sf_strerror(file));
    if (got == 0) break;
    total += static_cast<std::size_t>(got) * n_ch;
    if (total / n_ch > max_frames)
      throw AudioError(origin + ": audio longer than the header says or than the limit (" + std::to_string(max_frames) +
                       " frames)");
    if (total > kMaxTotalSamples)
      throw AudioError(origin + ": audio too long (more than " + std::to_string(kMaxTotalSamples) + " samples)");
    for (std::size_t c = 0; c < n_ch; ++c) {
      auto& ch = clip.channels[c];
      for (sf_count_t i = 0; i < got; ++i) {
        float v = chunk[static_cast<std::size_t>(i) * n_ch + c];
        if (!std::isfinite(v)) throw AudioError(origin + ": non-finite sample value");
        ch.push_back(std::clamp(v, -1.0f, 1.0f));
      }
    }
    if (got < kChunkFrames) break;
  }
  if (sf_error(file) != SF_ERR_NO_ERROR && total == 0)
    throw AudioError(origin + ": decode error: " + sf_strerror(file));
  if (clip.frames() == 0) throw AudioError(origin + ": file contains no audio frames");
  return clip;
}

int subtype_for(SampleFormat format) {
  switch (format) {
    case SampleFormat::pcm16: return SF_FORMAT_PCM_16;
    case SampleFormat::pcm24: return SF_FORMAT_PCM_24;
    case SampleFormat::float32: return SF_FORMAT_FLOAT;
  }
  return SF_FORMAT_PCM_16;
}

void write_frames(SNDFILE* file, const AudioClip& clip, const std::string& origin) {
  const std::size_t n_ch = clip.channel_count();
  constexpr std::size_t kChunk = 16384;
  std::vector<float> interleaved(kChunk * n_ch);
  for (std::size_t start = 0; start < clip.frames(); start += kChunk) {
    const std::size_t n = std::min(kChunk, clip.frames() - start);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t c = 0; c < n_ch; ++c) {
        const float v = clip.channels[c][start + i];
        interleaved[i * n_ch + c] = std::isfinite(v) ? std::clamp(v, -1.0f, 1.0f) : 0.0f;
      }
    if (sf_writef_float(file, interleaved.data(), static_cast<sf_count_t>(n)) != static_cast<sf_count_t>(n))
      throw AudioError(origin + ": write failed: " + sf_strerror(file));
  }
}

void check_writable(const AudioClip& clip, const std::string& origin) {
  check_clip(clip, origin);
  if (clip.channel_count() > static_cast<std::size_t>(kMaxChannels))
    throw AudioError(origin + ": too many channels");
  if (clip.sample_rate > kMaxSampleRate) throw AudioError(origin + ": sample rate too high");
}

SF_INFO info_for(const AudioClip& clip, int format) {
  SF_INFO info{};
  info.samplerate = clip.sample_rate;
  info.channels = static_cast<int>(clip.channel_count());
  info.format = format;
  return info;
}

}  // namespace

AudioClip read_audio(const std::filesystem::path& path) {
  const std::string origin = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw AudioError(origin + ": no such audio file");
  if (std::filesystem::file_size(path, ec) == 0) throw AudioError(origin + ": file is empty");
  SF_INFO info{};
  SndfilePtr file(sf_open(path.c_str(), SFM_READ, &info));
  if (!file) throw AudioError(origin + ": cannot decode audio: " + sf_strerror(nullptr));
  return read_all(file.get(), info, origin);
}

AudioClip decode_audio(const std::string& bytes) {
  const std::string origin = "audio buffer";
  if (bytes.empty()) throw AudioError(origin + ": empty");
  MemoryFile mem{bytes, 0};
  SF_VIRTUAL_IO io = memory_io();
  SF_INFO info{};
  SndfilePtr file(sf_open_virtual(&io, SFM_READ, &info, &mem));
  if (!file) throw AudioError(origin + ": cannot decode audio: " + sf_strerror(nullptr));
  return read_all(file.get(), info, origin);
}

namespace {

std::uint32_t le32(const std::string& b, std::size_t at) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3])) << 24;
}

// libsndfile quietly shortens a WAV "data" chunk that claims more bytes than the file has; an
// upload whose header lies like that is refused instead (0 and 0xFFFFFFFF mean "length not
// known", as streaming writers leave them, and are accepted).
std::uint16_t le16(const std::string& b, std::size_t at) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(b[at]) | (static_cast<unsigned char>(b[at + 1]) << 8));
}

// The fmt chunk's block align is the size of one frame; libsndfile trusts it for PCM, so a
// value of 0 or one that disagrees with channels × bytes per sample would make it read frames
// of the wrong size (or divide by zero). `fmt` is the offset of the chunk's payload.
void check_wav_block_align(const std::string& bytes, std::size_t fmt, const std::string& origin) {
  const std::uint16_t format_tag = le16(bytes, fmt);
  const std::uint16_t channels = le16(bytes, fmt + 2);
  const std::uint16_t block_align = le16(bytes, fmt + 12);
  const std::uint16_t bits = le16(bytes, fmt + 14);
  if (block_align == 0) throw AudioError(origin + ": the WAV header gives a block align of 0");
  const bool pcm_like = format_tag == 1 || format_tag == 3 || format_tag == 0xFFFE;  // PCM, float, extensible
  if (pcm_like && channels > 0 && bits > 0) {
    const unsigned expected = static_cast<unsigned>(channels) * ((bits + 7u) / 8u);
    if (block_align != expected)
      throw AudioError(origin + ": the WAV header gives a block align of " + std::to_string(block_align) + " bytes, but " +
                       std::to_string(channels) + " channel(s) of " + std::to_string(bits) + "-bit samples need " +
                       std::to_string(expected));
  }
}

void check_wav_header(const std::string& bytes, const std::string& origin) {
  if (bytes.size() < 12 || bytes.compare(0, 4, "RIFF") != 0 || bytes.compare(8, 4, "WAVE") != 0) return;
  std::size_t at = 12;
  while (at + 8 <= bytes.size()) {
    const std::uint32_t size = le32(bytes, at + 4);
    if (bytes.compare(at, 4, "fmt ") == 0 && size >= 16 && at + 8 + 16 <= bytes.size())
      check_wav_block_align(bytes, at + 8, origin);
    if (bytes.compare(at, 4, "data") == 0) {
      const std::size_t available = bytes.size() - (at + 8);
      if (size != 0 && size != 0xFFFFFFFFu && size > available)
        throw AudioError(origin + ": the WAV header claims " + std::to_string(size) + " bytes of audio but the file has only " +
                         std::to_string(available) + " after it");
      return;
    }
    at += 8 + static_cast<std::size_t>(size) + (size & 1u);
  }
}

}  // namespace

AudioClip decode_upload(const std::string& bytes, const UploadLimits& limits) {
  const std::string origin = "uploaded sound";
  if (bytes.empty()) throw AudioError(origin + ": empty");
  check_wav_header(bytes, origin);
  MemoryFile mem{bytes, 0};
  SF_VIRTUAL_IO io = memory_io();
  SF_INFO info{};
  SndfilePtr file(sf_open_virtual(&io, SFM_READ, &info, &mem));
  if (!file)
    throw AudioError(origin + ": not a WAV, FLAC or OGG file libsndfile can decode (" + sf_strerror(nullptr) + ")");
  // Everything below is decided from the header, before a single sample is decoded.
  if (info.channels <= 0 || info.channels > kMaxChannels)
    throw AudioError(origin + ": the header gives " + std::to_string(info.channels) + " channels (1.." +
                     std::to_string(kMaxChannels) + " accepted)");
  if (info.samplerate < limits.min_sample_rate || info.samplerate > limits.max_sample_rate)
    throw AudioError(origin + ": the header gives a sample rate of " + std::to_string(info.samplerate) + " Hz (" +
                     std::to_string(limits.min_sample_rate) + ".." + std::to_string(limits.max_sample_rate) +
                     " Hz accepted)");
  const double max_frames_d = limits.max_seconds * info.samplerate;
  // libsndfile reports SF_COUNT_MAX when a stream does not say its length; then the limit is
  // enforced while decoding instead.
  const bool length_known = info.frames > 0 && info.frames < std::numeric_limits<sf_count_t>::max() / 2;
  if (length_known && static_cast<double>(info.frames) > max_frames_d)
    throw AudioError(origin + ": " + std::to_string(static_cast<double>(info.frames) / info.samplerate) +
                     " s long; the limit is " + std::to_string(limits.max_seconds) + " s");
  const int major = info.format & SF_FORMAT_TYPEMASK;
  const int bytes_per_sample = [&] {
    if (major == SF_FORMAT_FLAC || major == SF_FORMAT_OGG || major == SF_FORMAT_MPEG) return 0;  // compressed
    switch (info.format & SF_FORMAT_SUBMASK) {
      case SF_FORMAT_PCM_S8: case SF_FORMAT_PCM_U8: return 1;
      case SF_FORMAT_PCM_16: return 2;
      case SF_FORMAT_PCM_24: return 3;
      case SF_FORMAT_PCM_32: case SF_FORMAT_FLOAT: return 4;
      case SF_FORMAT_DOUBLE: return 8;
      default: return 0;
    }
  }();
  if (length_known && bytes_per_sample > 0) {
    // Uncompressed PCM: the claimed length must fit in the bytes we were given.
    const double claimed = static_cast<double>(info.frames) * info.channels * bytes_per_sample;
    if (claimed > static_cast<double>(bytes.size()))
      throw AudioError(origin + ": the header claims " + std::to_string(info.frames) + " frames (" +
                       std::to_string(static_cast<long long>(claimed)) + " bytes) but the file has only " +
                       std::to_string(bytes.size()) + " bytes");
  }
  const auto max_frames = static_cast<std::size_t>(
      length_known ? std::min<double>(static_cast<double>(info.frames) * 1.01 + 4096, max_frames_d) : max_frames_d);
  AudioClip clip = read_all(file.get(), info, origin, max_frames);
  if (length_known && static_cast<double>(clip.frames()) < 0.99 * static_cast<double>(info.frames))
    throw AudioError(origin + ": the header claims " + std::to_string(info.frames) + " frames but only " +
                     std::to_string(clip.frames()) + " could be decoded (truncated or corrupt file)");
  return clip;
}

void write_wav(const std::filesystem::path& path, const AudioClip& clip, SampleFormat format) {
  const std::string origin = path.string();
  check_writable(clip, origin);
  SF_INFO info = info_for(clip, SF_FORMAT_WAV | subtype_for(format));
  SndfilePtr file(sf_open(path.c_str(), SFM_WRITE, &info));
  if (!file) throw AudioError(origin + ": cannot open for writing: " + sf_strerror(nullptr));
  write_frames(file.get(), clip, origin);
}

void write_audio(const std::filesystem::path& path, const AudioClip& clip) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  int format = 0;
  if (ext == ".wav") format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  else if (ext == ".flac") format = SF_FORMAT_FLAC | SF_FORMAT_PCM_16;
  else if (ext == ".ogg") format = SF_FORMAT_OGG | SF_FORMAT_VORBIS;
  else throw AudioError(path.string() + ": unknown audio extension '" + ext + "' (use .wav, .flac or .ogg)");
  const std::string origin = path.string();
  check_writable(clip, origin);
  SF_INFO info = info_for(clip, format);
  if (!sf_format_check(&info)) throw AudioError(origin + ": format not supported for this clip (rate/channels)");
  SndfilePtr file(sf_open(path.c_str(), SFM_WRITE, &info));
  if (!file) throw AudioError(origin + ": cannot open for writing: " + sf_strerror(nullptr));
  write_frames(file.get(), clip, origin);
}

std::string encode_wav(const AudioClip& clip, SampleFormat format) {
  const std::string origin = "wav encoder";
  check_writable(clip, origin);
  MemoryFile mem;
  SF_VIRTUAL_IO io = memory_io();
  SF_INFO info = info_for(clip, SF_FORMAT_WAV | subtype_for(format));
  {
    SndfilePtr file(sf_open_virtual(&io, SFM_WRITE, &info, &mem));
    if (!file) throw AudioError(origin + ": " + sf_strerror(nullptr));
    write_frames(file.get(), clip, origin);
  }  // closing finalises the header
  return mem.data;
}

AudioClip resample(const AudioClip& clip, int target_rate) {
  check_clip(clip, "resample");
  if (target_rate <= 0 || target_rate > kMaxSampleRate)
    throw AudioError("resample: bad target rate " + std::to_string(target_rate));
  if (target_rate == clip.sample_rate) return clip;
  const double ratio = static_cast<double>(target_rate) / clip.sample_rate;
  if (src_is_valid_ratio(ratio) == 0)
    throw AudioError("resample: ratio " + std::to_string(ratio) + " outside libsamplerate's 1/256..256");
  const auto out_frames = static_cast<std::size_t>(std::llround(static_cast<double>(clip.frames()) * ratio));
  if (out_frames * clip.channel_count() > kMaxTotalSamples) throw AudioError("resample: result too long");
  AudioClip out;
  out.sample_rate = target_rate;
  for (const auto& ch : clip.channels) {
    // Zero tail so the converter flushes its filter delay and the output has the full length.
    std::vector<float> input(ch);
    input.resize(ch.size() + static_cast<std::size_t>(std::ceil(64.0 / std::min(1.0, ratio))) + 64, 0.0f);
    std::vector<float> output(static_cast<std::size_t>(std::ceil(static_cast<double>(input.size()) * ratio)) + 16);
    SRC_DATA data{};
    data.data_in = input.data();
    data.input_frames = static_cast<long>(input.size());
    data.data_out = output.data();
    data.output_frames = static_cast<long>(output.size());
    data.src_ratio = ratio;
    data.end_of_input = 1;
    const int err = src_simple(&data, SRC_SINC_MEDIUM_QUALITY, 1);
    if (err != 0) throw AudioError(std::string("resample: ") + src_strerror(err));
    output.resize(std::min(out_frames, static_cast<std::size_t>(data.output_frames_gen)));
    output.resize(out_frames, 0.0f);
    for (auto& v : output) v = std::clamp(v, -1.0f, 1.0f);
    out.channels.push_back(std::move(output));
  }
  return out;
}

AudioClip read_audio_resampled(const std::filesystem::path& path, int rate, bool mono) {
  AudioClip clip = read_audio(path);
  if (mono && clip.channel_count() > 1) {
    AudioClip m;
    m.sample_rate = clip.sample_rate;
    m.channels.push_back(clip.mono());
    clip = std::move(m);
  }
  return resample(clip, rate);
}

}  // namespace startle::audio
