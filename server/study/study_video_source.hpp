// Where a study's video comes from, as the study routes need it: a file this server serves to the
// participant through their own link (a stored trial's rendered video, a survey video, or a path
// of this server that serves one), or an outside http(s) URL the participant's browser loads.
// The routes ask when a study is created (a source that plays nothing is refused with 422 naming
// the field) and again whenever a participant plays it (files can be deleted in between).
#pragma once
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "core/study/study_model.hpp"

namespace startle::server::study {

struct StudyVideoSource {
  bool external = false;       // true: `url` is loaded by the browser, the server checks nothing
  std::string url;             // external only
  std::filesystem::path file;  // otherwise: the video on disk …
  std::string mime;            // … and its type (video/webm, video/mp4)
};

// Why a video source plays nothing; `field` is the source's key ("trial", "survey_video", "url").
class StudyVideoError : public std::runtime_error {
 public:
  StudyVideoError(std::string field, const std::string& reason) : std::runtime_error(reason), field(std::move(field)) {}
  std::string field;
};

// Throws StudyVideoError.
using StudyVideoResolver = std::function<StudyVideoSource(const startle::study::StudyVideo&)>;

}  // namespace startle::server::study
