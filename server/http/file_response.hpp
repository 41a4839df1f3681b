// Answers a GET/HEAD for one file on disk: a strong ETag (size + mtime) with If-None-Match → 304,
// and single byte ranges (Range: bytes=a-b | a- | -n) → 206 with Content-Range, honouring
// If-Range; unsatisfiable or malformed ranges → 416 JSON error. Files above `max_bytes` are only
// served in ranges.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "server/http/router.hpp"

namespace startle::server {

struct ByteRange {
  std::uint64_t first = 0, last = 0;  // inclusive
};

// Parses a Range header against a file size; nullopt for "serve everything" is never returned:
// throws HttpError(416) when the header is malformed, multi-range or unsatisfiable.
ByteRange parse_range(std::string_view header, std::uint64_t size);

Response file_response(const Request& req, const std::filesystem::path& file, const std::string& mime,
                       const std::string& cache_control = "no-cache",
                       std::uint64_t max_bytes = 512ull * 1024 * 1024);

}  // namespace startle::server
