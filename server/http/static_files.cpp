#include "server/http/static_files.hpp"

#include <fstream>
#include <map>
#include <sstream>

namespace startle::server {
namespace fs = std::filesystem;

std::string mime_type_for(const fs::path& file) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".wasm", "application/wasm"}, {".png", "image/png"},
      {".jpg", "image/jpeg"}, {".jpeg", "image/jpeg"}, {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"}, {".wav", "audio/wav"}, {".flac", "audio/flac"},
      {".ogg", "audio/ogg"}, {".webm", "video/webm"}, {".mp4", "video/mp4"},
      {".txt", "text/plain; charset=utf-8"}, {".map", "application/json"},
      {".data", "application/octet-stream"}, {".tflite", "application/octet-stream"},
      {".binarypb", "application/octet-stream"}, {".woff2", "font/woff2"}};
  auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

StaticFiles::StaticFiles(fs::path root) : root_(fs::weakly_canonical(std::move(root))) {}

namespace {

std::string percent_decode(std::string_view s, bool& ok) {
  std::string out;
  ok = true;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%') {
      if (i + 2 >= s.size() || !std::isxdigit(static_cast<unsigned char>(s[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
        ok = false;
        return {};
      }
      out.push_back(static_cast<char>(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

}  // namespace

Response StaticFiles::serve(const Request& req) const {
  std::string_view target = req.target();
  target = target.substr(0, target.find('?'));
  bool ok = false;
  const std::string path = percent_decode(target, ok);
  if (!ok || path.empty() || path[0] != '/' || path.find('\0') != std::string::npos)
    return error_response(req, http::status::bad_request, "bad path");
  for (const auto& part : fs::path(path))
    if (part == "..") return error_response(req, http::status::bad_request, "path traversal is not allowed");

  fs::path file = root_ / fs::path(path).relative_path();
  std::error_code ec;
  if (fs::is_directory(file, ec)) file /= "index.html";
  const fs::path canonical = fs::weakly_canonical(file, ec);
  const auto rel = canonical.lexically_relative(root_);
  if (ec || rel.empty() || *rel.begin() == "..")
    return error_response(req, http::status::bad_request, "path outside the web root");
  if (!fs::is_regular_file(canonical, ec))
    return error_response(req, http::status::not_found, "no such file", {{"path", path}});

  const auto size = fs::file_size(canonical, ec);
  const auto mtime = fs::last_write_time(canonical, ec).time_since_epoch().count();
  std::ostringstream etag;
  etag << '"' << std::hex << size << '-' << mtime << '"';
  if (req[http::field::if_none_match] == etag.str()) {
    Response res{http::status::not_modified, req.version()};
    res.set(http::field::etag, etag.str());
    res.keep_alive(req.keep_alive());
    return res;
  }
  std::ifstream in(canonical, std::ios::binary);
  std::ostringstream body;
  body << in.rdbuf();
  Response res{http::status::ok, req.version()};
  res.set(http::field::content_type, mime_type_for(canonical));
  res.set(http::field::etag, etag.str());
  res.set(http::field::cache_control, "no-cache");
  res.keep_alive(req.keep_alive());
  res.body() = body.str();
  res.prepare_payload();
  return res;
}

}  // namespace startle::server
