#include "server/http/file_response.hpp"

#include <charconv>
#include <fstream>
#include <sstream>

namespace startle::server {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void unsatisfiable(const std::string& why, std::uint64_t size) {
  throw HttpError(http::status::range_not_satisfiable, "bad Range: " + why, {{"size", size}});
}

bool parse_u64(std::string_view s, std::uint64_t& out) {
  if (s.empty() || s.size() > 19) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

std::string read_range(const fs::path& file, std::uint64_t first, std::uint64_t count) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw HttpError(http::status::internal_server_error, "cannot read file");
  in.seekg(static_cast<std::streamoff>(first));
  std::string body(count, '\0');
  in.read(body.data(), static_cast<std::streamsize>(count));
  body.resize(static_cast<std::size_t>(in.gcount()));
  return body;
}

}  // namespace

ByteRange parse_range(std::string_view h, std::uint64_t size) {
  constexpr std::string_view unit = "bytes=";
  if (h.substr(0, unit.size()) != unit) unsatisfiable("only 'bytes=' ranges are supported", size);
  h.remove_prefix(unit.size());
  if (h.find(',') != std::string_view::npos) unsatisfiable("multiple ranges are not supported", size);
  const auto dash = h.find('-');
  if (dash == std::string_view::npos) unsatisfiable("expected first-last", size);
  const auto a = h.substr(0, dash), b = h.substr(dash + 1);
  ByteRange r;
  if (a.empty()) {  // suffix: the last n bytes
    std::uint64_t n = 0;
    if (!parse_u64(b, n) || n == 0) unsatisfiable("bad suffix length", size);
    if (size == 0) unsatisfiable("empty file", size);
    r.first = n >= size ? 0 : size - n;
    r.last = size - 1;
    return r;
  }
  if (!parse_u64(a, r.first)) unsatisfiable("bad first byte", size);
  if (b.empty()) r.last = size == 0 ? 0 : size - 1;
  else if (!parse_u64(b, r.last)) unsatisfiable("bad last byte", size);
  if (r.first >= size) unsatisfiable("first byte beyond the end", size);
  if (r.last < r.first) unsatisfiable("last byte before first byte", size);
  if (r.last >= size) r.last = size - 1;
  return r;
}

Response file_response(const Request& req, const fs::path& file, const std::string& mime,
                       const std::string& cache_control, std::uint64_t max_bytes) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) throw HttpError(http::status::not_found, "no such file");
  const auto mtime = fs::last_write_time(file, ec).time_since_epoch().count();
  std::ostringstream tag;
  tag << '"' << std::hex << size << '-' << mtime << '"';
  const std::string etag = tag.str();

  auto base = [&](http::status status) {
    Response res{status, req.version()};
    res.set(http::field::etag, etag);
    res.set(http::field::accept_ranges, "bytes");
    res.set(http::field::cache_control, cache_control);
    res.keep_alive(req.keep_alive());
    return res;
  };
  const auto inm = req[http::field::if_none_match];
  if (!inm.empty() && (inm == etag || inm == "*")) {
    Response res = base(http::status::not_modified);
    return res;
  }
  const auto range = req[http::field::range];
  const auto if_range = req[http::field::if_range];
  const bool use_range = !range.empty() && (if_range.empty() || if_range == etag);
  if (use_range) {
    ByteRange r;
    try {
      r = parse_range(range, size);
    } catch (HttpError& e) {
      Response res = error_response(req, e.status, e.what(), e.detail);
      res.set(http::field::content_range, "bytes */" + std::to_string(size));
      return res;
    }
    const std::uint64_t count = r.last - r.first + 1;
    if (count > max_bytes) throw HttpError(http::status::range_not_satisfiable, "range too large", {{"max_bytes", max_bytes}});
    Response res = base(http::status::partial_content);
    res.set(http::field::content_type, mime);
    res.set(http::field::content_range,
            "bytes " + std::to_string(r.first) + "-" + std::to_string(r.last) + "/" + std::to_string(size));
    res.body() = req.method() == http::verb::head ? std::string() : read_range(file, r.first, count);
    res.content_length(count);
    return res;
  }
  if (size > max_bytes)
    throw HttpError(http::status::range_not_satisfiable, "file too large to send whole; request byte ranges",
                    {{"size", size}, {"max_bytes", max_bytes}});
  Response res = base(http::status::ok);
  res.set(http::field::content_type, mime);
  res.body() = req.method() == http::verb::head ? std::string() : read_range(file, 0, size);
  res.content_length(size);
  return res;
}

}  // namespace startle::server
