// Makes videos in the background, one at a time on one thread, so a trial's Done never waits
// for encoding: trial videos (stored as the trial's media) and survey videos (files under
// <data_dir>/survey-videos). Each job's status can be polled; finished work survives restarts
// because the status of a missing job is read back from the files.
#pragma once
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/store/store.hpp"
#include "core/video/trial_video.hpp"

namespace startle::video {

class VideoJobs {
 public:
  VideoJobs(store::Store& store, VideoParams params);
  ~VideoJobs();  // cancels the running job, drops queued ones, joins the thread
  VideoJobs(const VideoJobs&) = delete;
  VideoJobs& operator=(const VideoJobs&) = delete;

  // Queues the trial's video (again, if it exists). VideoError for an unknown or unfinished
  // trial (checked now, so a request gets a clear answer). `wait_for_done_s`: a trial that is
  // still being stored (status "running") is waited for that long before giving up.
  // Each style is its own job and media file (video.webm, stimulus.webm …).
  nlohmann::json request_trial(const std::string& trial_id, double wait_for_done_s = 0, VideoStyle style = VideoStyle::analysis);
  // {"status": "none"|"queued"|"encoding"|"done"|"failed", "style", "progress" (0..1, while
  // encoding), "error"?, "media"?, …}
  nlohmann::json trial_status(const std::string& trial_id, VideoStyle style = VideoStyle::analysis);

  // Queues a survey video; returns its status (with the new "id").
  // source camera: each trial's camera.webm (VideoError now when a trial has none).
  nlohmann::json request_survey(const std::vector<std::string>& trial_ids, const std::vector<std::string>& titles,
                                VideoStyle style = VideoStyle::analysis, VideoSource source = VideoSource::render);
  std::optional<nlohmann::json> survey_status(const std::string& id);  // nullopt: unknown id
  std::filesystem::path survey_file(const std::string& id) const;      // where it is (or will be)
  const VideoParams& params() const { return params_; }

  // A webcam recording of the trial uploaded to `upload` (this takes the file over and removes
  // it when done): queued to be cut to [start_s, start_s + duration_s) and stored as the trial's
  // camera.webm. VideoError now for an unknown trial or a bad span.
  nlohmann::json request_camera(const std::string& trial_id, const std::filesystem::path& upload, double start_s,
                                double duration_s);
  // {"status": "none"|"queued"|"encoding"|"done"|"failed", "error"?, "media"?, "duration_s"?}
  nlohmann::json camera_status(const std::string& trial_id);

  // Blocks until nothing is queued or running (tests, shutdown).
  void wait_idle();

 private:
  struct Job {
    std::string key;  // "trial:<id>" or "survey:<id>"
    std::function<nlohmann::json()> run;
  };
  void enqueue(Job job);
  // The params of one job: its style, and progress reported into the job's status.
  VideoParams job_params(VideoStyle style, const std::string& key);
  void loop();

  store::Store& store_;
  VideoParams params_;
  std::atomic<bool> cancel_{false};
  std::mutex mutex_;
  std::condition_variable cv_, idle_cv_;
  std::deque<Job> queue_;
  bool busy_ = false, stopping_ = false;
  std::map<std::string, nlohmann::json> status_;
  std::thread thread_;
};

}  // namespace startle::video
