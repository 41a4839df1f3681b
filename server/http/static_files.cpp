#include "server/http/static_files.hpp"

#include <map>

#include "server/http/file_response.hpp"
#include "server/http/http_util.hpp"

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


Response StaticFiles::serve(const Request& req) const {
  std::string_view target = req.target();
  target = target.substr(0, target.find('?'));
  const auto decoded = percent_decode(target);
  const std::string path = decoded.value_or("");
  if (!decoded || path.empty() || path[0] != '/' || path.find('\0') != std::string::npos)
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

  return file_response(req, canonical, mime_type_for(canonical));
}

}  // namespace startle::server
