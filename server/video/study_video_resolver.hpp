// Resolves a study video's source (server/study/study_video_source.hpp) against the trial store
// and the survey videos: a trial's rendered video, a finished survey video, or one of this
// server's paths that serve those files; any other local path is refused (e.g.
// /api/trials/{id}/video answers with the video job's JSON status, not a video).
#pragma once
#include "core/store/store.hpp"
#include "core/video/video_jobs.hpp"
#include "server/study/study_video_source.hpp"

namespace startle::server {

study::StudyVideoSource resolve_study_video(const startle::study::StudyVideo& video, store::Store& store,
                                            video::VideoJobs& jobs);

}  // namespace startle::server
