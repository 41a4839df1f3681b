#include "server/ws/frame_header.hpp"

#include <bit>
#include <cstring>
#include <utility>

namespace startle::server {
namespace {

template <class T>
void put(std::string& out, T v) {
  // Little-endian on the wire whatever the host (x86/ARM are little-endian; keep it explicit).
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

template <class T>
T get(std::string_view in, std::size_t offset) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, in.data() + offset, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

}  // namespace

std::string encode_frame(const FrameHeader& h, std::string_view jpeg) {
  if (h.trial_id.size() > 1024) throw std::invalid_argument("trial id too long for a frame header");
  if (jpeg.size() > 0xffffffffu) throw std::invalid_argument("JPEG too large for a frame header");
  std::string out;
  out.reserve(kFrameFixedHeader + h.trial_id.size() + jpeg.size());
  out.append("STFR", 4);
  put<std::uint16_t>(out, kFrameVersion);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(kFrameFixedHeader + h.trial_id.size()));
  put<std::uint64_t>(out, h.frame_id);
  put<double>(out, h.t);
  put<float>(out, h.head_yaw_deg);
  put<std::int16_t>(out, h.view);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(h.trial_id.size()));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(jpeg.size()));
  out.append(h.trial_id);
  out.append(jpeg);
  return out;
}

DecodedFrame decode_frame(std::string_view m) {
  if (m.size() < kFrameFixedHeader) throw FrameDecodeError("frame message shorter than its header");
  if (m.substr(0, 4) != "STFR") throw FrameDecodeError("not a startle frame (bad magic)");
  if (get<std::uint16_t>(m, 4) != kFrameVersion) throw FrameDecodeError("unsupported frame header version");
  const auto header_len = get<std::uint16_t>(m, 6);
  const auto trial_len = get<std::uint16_t>(m, 30);
  const auto jpeg_len = get<std::uint32_t>(m, 32);
  if (header_len != kFrameFixedHeader + trial_len) throw FrameDecodeError("inconsistent frame header length");
  if (m.size() != static_cast<std::size_t>(header_len) + jpeg_len)
    throw FrameDecodeError("frame length does not match its header");
  DecodedFrame d;
  d.header.frame_id = get<std::uint64_t>(m, 8);
  d.header.t = get<double>(m, 16);
  d.header.head_yaw_deg = get<float>(m, 24);
  d.header.view = get<std::int16_t>(m, 28);
  d.header.trial_id = std::string(m.substr(kFrameFixedHeader, trial_len));
  d.jpeg = m.substr(header_len, jpeg_len);
  return d;
}

}  // namespace startle::server
