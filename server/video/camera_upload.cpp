#include "server/video/camera_upload.hpp"

#include <atomic>
#include <fstream>
#include <random>

#include "server/api/request_body.hpp"
#include "server/http/http_util.hpp"

namespace startle::server {
namespace fs = std::filesystem;

namespace {

// WebM is Matroska: it opens with the EBML magic 1A 45 DF A3. MP4 has "ftyp" at byte 4.
bool looks_like_video(const std::string& body) {
  if (body.size() >= 4 && static_cast<unsigned char>(body[0]) == 0x1A && static_cast<unsigned char>(body[1]) == 0x45 &&
      static_cast<unsigned char>(body[2]) == 0xDF && static_cast<unsigned char>(body[3]) == 0xA3)
    return true;
  return body.size() >= 8 && body.compare(4, 4, "ftyp") == 0;
}

double seconds_param(const std::map<std::string, std::string>& q, const std::string& key, double max) {
  const auto it = q.find(key);
  if (it == q.end()) throw HttpError(http::status::bad_request, "query parameter '" + key + "' is required (seconds)");
  return parse_double_field(key, it->second, 0, max);
}

std::string fresh_name() {
  static std::atomic<unsigned> counter{0};
  static const unsigned salt = std::random_device{}();
  return "camera-upload-" + std::to_string(salt) + "-" + std::to_string(counter++) + ".bin";
}

}  // namespace

CameraUpload read_camera_upload(const Request& req, const std::string& query, const fs::path& dir) {
  const std::string type(req[http::field::content_type]);
  if (type.rfind("video/", 0) != 0)
    throw HttpError(http::status::unsupported_media_type, "send the recording as the body with Content-Type video/webm or video/mp4");
  const auto q = parse_query(query);
  for (const auto& [k, v] : q)
    if (k != "start_s" && k != "duration_s")
      throw HttpError(http::status::bad_request, "unknown query parameter '" + k + "'", {{"known", {"start_s", "duration_s"}}});
  CameraUpload u;
  u.start_s = seconds_param(q, "start_s", 3600);
  u.duration_s = seconds_param(q, "duration_s", 3600);
  if (u.duration_s <= 0) throw HttpError(http::status::bad_request, "'duration_s' must be more than 0 s");
  const std::string& body = req.body();
  if (!looks_like_video(body))
    throw HttpError(http::status::unsupported_media_type, "the body is not a WebM or MP4 video", {{"bytes", body.size()}});
  std::error_code ec;
  fs::create_directories(dir, ec);
  u.file = dir / fresh_name();
  std::ofstream out(u.file, std::ios::binary);
  out.write(body.data(), static_cast<std::streamsize>(body.size()));
  out.close();
  if (!out) {
    fs::remove(u.file, ec);
    throw HttpError(http::status::insufficient_storage, "cannot store the recording");
  }
  return u;
}

}  // namespace startle::server
