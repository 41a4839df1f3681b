// Unguessable participant tokens: 256 bits from the operating system's CSPRNG
// (getrandom(2), falling back to /dev/urandom), written as 64 lowercase hex digits.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace startle::study {

// Fills `size` bytes from the CSPRNG; throws std::runtime_error when none is available.
std::vector<std::uint8_t> secure_random_bytes(std::size_t size);

std::string new_token(std::size_t bytes = 32);

// A well-formed token (hex, 32..128 digits): cheap rejection before any database lookup.
bool looks_like_token(const std::string& s);

// Compares in time independent of where the strings differ.
bool constant_time_equal(const std::string& a, const std::string& b);

}  // namespace startle::study
