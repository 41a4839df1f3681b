#include "core/study/token.hpp"

#include <sys/random.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace startle::study {

std::vector<std::uint8_t> secure_random_bytes(std::size_t size) {
  std::vector<std::uint8_t> out(size);
  std::size_t filled = 0;
  while (filled < size) {
    const ssize_t got = ::getrandom(out.data() + filled, size - filled, 0);
    if (got < 0) {
      if (errno == EINTR) continue;
      break;  // e.g. ENOSYS in an old container: use the device instead
    }
    filled += static_cast<std::size_t>(got);
  }
  if (filled < size) {
    std::ifstream urandom("/dev/urandom", std::ios::binary);
    urandom.read(reinterpret_cast<char*>(out.data() + filled), static_cast<std::streamsize>(size - filled));
    if (!urandom) throw std::runtime_error("no secure random source (getrandom and /dev/urandom both failed)");
  }
  return out;
}

std::string new_token(std::size_t bytes) {
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  for (auto b : secure_random_bytes(bytes)) {
    out += hex[b >> 4];
    out += hex[b & 0xF];
  }
  return out;
}

bool looks_like_token(const std::string& s) {
  if (s.size() < 32 || s.size() > 128) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace startle::study
