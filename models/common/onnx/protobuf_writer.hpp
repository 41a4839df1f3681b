// Just enough protocol-buffer encoding (varints, length-delimited fields, fixed32 floats) to
// write ONNX ModelProto files without a protobuf dependency.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace startle::onnx {

class ProtoWriter {
 public:
  void varint_field(int field, std::uint64_t v) {
    key(field, 0);
    varint(v);
  }
  void float_field(int field, float v) {
    key(field, 5);
    char b[4];
    std::memcpy(b, &v, 4);
    bytes_.append(b, 4);
  }
  void bytes_field(int field, const std::string& data) {
    key(field, 2);
    varint(data.size());
    bytes_ += data;
  }
  void message_field(int field, const ProtoWriter& m) { bytes_field(field, m.bytes_); }
  const std::string& bytes() const { return bytes_; }

 private:
  void key(int field, int wire) { varint((static_cast<std::uint64_t>(field) << 3) | static_cast<std::uint64_t>(wire)); }
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      bytes_ += static_cast<char>((v & 0x7f) | 0x80);
      v >>= 7;
    }
    bytes_ += static_cast<char>(v);
  }
  std::string bytes_;
};

}  // namespace startle::onnx
