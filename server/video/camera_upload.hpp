// The dashboard's webcam upload (POST /api/trials/{id}/camera): a WebM or MP4 body and the span
// to keep, checked before anything is queued, then written to a file the video worker takes over.
#pragma once
#include <filesystem>
#include <string>

#include "server/http/router.hpp"

namespace startle::server {

struct CameraUpload {
  std::filesystem::path file;  // the body, written out
  double start_s = 0;          // where in it the kept span starts (1 s before the onset)
  double duration_s = 0;       // how long it is (to the trial's end)
};

// 415 unless the body is a WebM/Matroska or MP4 file (by its first bytes and Content-Type
// video/*), 400 for a missing or bad start_s / duration_s query parameter; writes the body into
// `dir` under a fresh name.
CameraUpload read_camera_upload(const Request& req, const std::string& query, const std::filesystem::path& dir);

}  // namespace startle::server
