#include "server/video/study_video_resolver.hpp"

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "core/video/camera_recording.hpp"
#include "core/video/ffmpeg_encoder.hpp"

namespace startle::server {
namespace {

using study::StudyVideoError;
using study::StudyVideoSource;

// "/api/trials/7/media/v.webm" → {"api", "trials", "7", "media", "v.webm"}; a query, a fragment or an
// empty segment gives {} (no route of this server that serves a file looks like that).
std::vector<std::string> path_segments(const std::string& path) {
  if (path.empty() || path[0] != '/' || path.find_first_of("?#") != std::string::npos) return {};
  std::vector<std::string> parts;
  std::size_t start = 1;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    if (end == start) return {};
    parts.push_back(path.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

StudyVideoSource trial_video(const std::string& field, const std::string& id, const std::string& media_name,
                             store::Store& store) {
  if (!store::is_safe_name(id) || !store.has_trial(id)) throw StudyVideoError(field, "no trial '" + id + "'");
  // A trial named without a file plays its stimulus video when it has one (what a survey
  // shows), else its analysis video.
  std::optional<StudyVideoSource> found;
  for (const auto& m : store.media_list(id)) {
    if (m.kind != "video" || (!media_name.empty() && m.name != media_name)) continue;
    if (!std::filesystem::is_regular_file(m.path)) continue;
    // The webcam recording plays only when asked for ("source": "camera").
    if (media_name.empty() && m.name == video::kCameraMediaName) continue;
    const bool stimulus = m.name.rfind("stimulus.", 0) == 0;
    if (!found || stimulus) found = StudyVideoSource{false, "", m.path, m.mime};
    if (stimulus) break;
  }
  if (found) return *found;
  if (media_name == video::kCameraMediaName)
    throw StudyVideoError(field, "trial '" + id + "' has no camera video (record it with the dashboard's \"record camera\")");
  if (!media_name.empty()) throw StudyVideoError(field, "trial '" + id + "' has no video named '" + media_name + "'");
  throw StudyVideoError(field, "trial '" + id + "' has no video yet (make one with POST /api/trials/" + id + "/video)");
}

StudyVideoSource survey_video(const std::string& field, const std::string& id, video::VideoJobs& jobs) {
  if (!store::is_safe_name(id)) throw StudyVideoError(field, "no survey video '" + id + "'");
  const auto status = jobs.survey_status(id);
  if (!status) throw StudyVideoError(field, "no survey video '" + id + "'");
  const std::string state = status->value("status", "");
  if (state != "done") throw StudyVideoError(field, "survey video '" + id + "' is not ready (status " + state + ")");
  const auto file = jobs.survey_file(id);
  if (!std::filesystem::is_regular_file(file)) throw StudyVideoError(field, "survey video '" + id + "' has no file");
  return {false, "", file, video::video_mime(jobs.params().encoder.format)};  // as GET …/file serves it
}

}  // namespace

StudyVideoSource resolve_study_video(const startle::study::StudyVideo& v, store::Store& store, video::VideoJobs& jobs) {
  if (!v.trial.empty() && v.camera) return trial_video("trial", v.trial, video::kCameraMediaName, store);
  if (!v.trial.empty()) return trial_video("trial", v.trial, "", store);
  if (!v.survey_video.empty()) return survey_video("survey_video", v.survey_video, jobs);
  if (v.url.rfind("http://", 0) == 0 || v.url.rfind("https://", 0) == 0) return {true, v.url, {}, ""};
  // A path of this server: only the two routes that answer with a video file.
  const auto parts = path_segments(v.url);
  if (parts.size() == 5 && parts[0] == "api" && parts[1] == "trials" && parts[3] == "media") {
    auto s = trial_video("url", parts[2], parts[4], store);
    if (s.mime.rfind("video/", 0) != 0) throw StudyVideoError("url", "'" + v.url + "' is not a video");
    return s;
  }
  if (parts.size() == 4 && parts[0] == "api" && parts[1] == "survey-videos" && parts[3] == "file")
    return survey_video("url", parts[2], jobs);
  throw StudyVideoError("url", "'" + v.url + "' does not serve a video on this server (name a stored trial with "
                               "{\"trial\": \"<id>\"} or a survey video with {\"survey_video\": \"<id>\"})");
}

}  // namespace startle::server
