// Walks the top-level fields of one protocol-buffer message (varint, fixed64, length-delimited,
// fixed32), bounds-checked, so startle can take ONNX files apart without a protobuf dependency.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace startle::onnx {

class ProtoFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ProtoField {
  int number = 0;
  int wire_type = 0;
  std::string_view payload;  // the value's bytes (for length-delimited fields: the content)
  std::string_view raw;      // key + value as they appear in the message
};

class ProtoReader {
 public:
  explicit ProtoReader(std::string_view message) : data_(message) {}
  // The next field, or false at the end; throws ProtoFormatError on truncated or malformed bytes.
  bool next(ProtoField& out);

 private:
  std::uint64_t varint();
  std::string_view take(std::uint64_t n);
  std::string_view data_;
  std::size_t pos_ = 0;
};

}  // namespace startle::onnx
