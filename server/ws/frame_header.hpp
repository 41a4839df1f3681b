// The binary WebSocket message for one camera frame: a fixed little-endian header, the trial id,
// then the JPEG bytes (never base64). Layout (offsets in bytes):
//   0 magic "STFR" | 4 u16 version (1) | 6 u16 header_len (36 + trial id length)
//   8 u64 frame_id | 16 f64 t (s) | 24 f32 head_yaw_deg | 28 i16 view (-1 live, 0..2 trial views)
//   30 u16 trial_id_len | 32 u32 jpeg_len | 36 trial id (UTF-8) | header_len… JPEG
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace startle::server {

struct FrameHeader {
  std::uint64_t frame_id = 0;
  double t = 0;
  float head_yaw_deg = 0;
  std::int16_t view = -1;
  std::string trial_id;
};

inline constexpr std::size_t kFrameFixedHeader = 36;
inline constexpr std::uint16_t kFrameVersion = 1;

class FrameDecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string encode_frame(const FrameHeader& h, std::string_view jpeg);

struct DecodedFrame {
  FrameHeader header;
  std::string_view jpeg;  // points into the decoded message
};
// Throws FrameDecodeError on a short, inconsistent or foreign message.
DecodedFrame decode_frame(std::string_view message);

}  // namespace startle::server
