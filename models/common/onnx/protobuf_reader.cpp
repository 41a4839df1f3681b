#include "models/common/onnx/protobuf_reader.hpp"

namespace startle::onnx {

std::uint64_t ProtoReader::varint() {
  std::uint64_t v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (pos_ >= data_.size()) throw ProtoFormatError("truncated varint at byte " + std::to_string(pos_));
    const auto b = static_cast<unsigned char>(data_[pos_++]);
    v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    if (!(b & 0x80)) return v;
  }
  throw ProtoFormatError("varint longer than 10 bytes at byte " + std::to_string(pos_));
}

std::string_view ProtoReader::take(std::uint64_t n) {
  if (n > data_.size() - pos_) throw ProtoFormatError("field runs past the end of the message at byte " + std::to_string(pos_));
  const auto out = data_.substr(pos_, static_cast<std::size_t>(n));
  pos_ += static_cast<std::size_t>(n);
  return out;
}

bool ProtoReader::next(ProtoField& out) {
  if (pos_ >= data_.size()) return false;
  const std::size_t start = pos_;
  const std::uint64_t key = varint();
  out.number = static_cast<int>(key >> 3);
  out.wire_type = static_cast<int>(key & 7);
  if (out.number <= 0) throw ProtoFormatError("field number 0 at byte " + std::to_string(start));
  const std::size_t value_start = pos_;
  switch (out.wire_type) {
    case 0:
      varint();
      out.payload = data_.substr(value_start, pos_ - value_start);
      break;
    case 1: out.payload = take(8); break;
    case 2: out.payload = take(varint()); break;
    case 5: out.payload = take(4); break;
    default: throw ProtoFormatError("unsupported wire type " + std::to_string(out.wire_type) + " at byte " + std::to_string(start));
  }
  out.raw = data_.substr(start, pos_ - start);
  return true;
}

}  // namespace startle::onnx
