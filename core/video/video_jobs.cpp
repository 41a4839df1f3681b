#include "core/video/video_jobs.hpp"

#include <spdlog/spdlog.h>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <random>

#include "core/video/camera_recording.hpp"
#include "core/video/scratch_file.hpp"
#include "core/video/trial_timeline.hpp"
#include "core/video/trial_video.hpp"
#include "core/video/video_error.hpp"

namespace startle::video {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kWorkerNice = 10;

std::string new_survey_id() {
  static std::mutex m;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(m);
  char buf[32];
  std::snprintf(buf, sizeof buf, "sv-%012llx", static_cast<unsigned long long>(rng() & 0xffffffffffffULL));
  return buf;
}

// The analysis video keeps the key it always had.
std::string trial_key(const std::string& trial_id, VideoStyle style) {
  return "trial:" + trial_id + (style == VideoStyle::analysis ? "" : ":" + video_style_name(style));
}

}  // namespace

VideoJobs::VideoJobs(store::Store& store, VideoParams params) : store_(store), params_(std::move(params)) {
  params_.cancel = &cancel_;
  thread_ = std::thread([this] { loop(); });
}

VideoJobs::~VideoJobs() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    queue_.clear();
  }
  cancel_ = true;
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void VideoJobs::enqueue(Job job) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw VideoError("the video worker is shutting down");
    auto it = status_.find(job.key);
    const bool pending = it != status_.end() && (it->second["status"] == "queued" || it->second["status"] == "encoding");
    if (pending) return;  // already on its way
    if (queue_.size() >= 100) throw VideoError("too many videos queued (100)");
    status_[job.key] = {{"status", "queued"}};
    queue_.push_back(std::move(job));
  }
  cv_.notify_all();
}

void VideoJobs::loop() {
  // Rendering and encoding are CPU-heavy and never urgent: this thread (and so the ffmpeg it
  // spawns, which inherits the calling thread's nice value on Linux) yields the CPU to a running
  // trial. Failing to lower the priority only costs that courtesy.
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), kWorkerNice) != 0)
    spdlog::debug("video worker: cannot lower its priority");
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      busy_ = false;
      idle_cv_.notify_all();
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
      status_[job.key] = {{"status", "encoding"}, {"progress", 0.0}};
    }
    json result;
    try {
      result = job.run();
      result["status"] = "done";
      spdlog::info("video {}: {:.1f} s of video in {:.1f} s", job.key, result.value("duration_s", 0.0),
                   result.value("encode_s", 0.0));
    } catch (const std::exception& e) {
      spdlog::warn("video {} failed: {}", job.key, e.what());
      result = {{"status", "failed"}, {"error", e.what()}};
    }
    std::lock_guard lock(mutex_);
    status_[job.key] = result;
  }
}

void VideoJobs::wait_idle() {
  std::unique_lock lock(mutex_);
  idle_cv_.wait(lock, [&] { return stopping_ || (!busy_ && queue_.empty()); });
}

VideoParams VideoJobs::job_params(VideoStyle style, const std::string& key) {
  VideoParams p = params_;
  p.style = style;
  p.on_progress = [this, key](double share) {
    std::lock_guard lock(mutex_);
    if (auto it = status_.find(key); it != status_.end() && it->second.value("status", "") == "encoding") it->second["progress"] = share;
  };
  return p;
}

json VideoJobs::request_trial(const std::string& trial_id, double wait_for_done_s, VideoStyle style) {
  if (!store::is_safe_name(trial_id)) throw VideoError("bad trial id '" + trial_id + "'");
  const auto trial = store_.trial(trial_id);
  if (!trial) throw VideoError("no such trial '" + trial_id + "'");
  const std::string status = trial->value("status", "");
  if (status != store::kDone && !(status == store::kRunning && wait_for_done_s > 0))
    throw VideoError("trial " + trial_id + " is '" + status + "': only completed trials have a video");
  const auto key = trial_key(trial_id, style);
  enqueue({key, [this, trial_id, wait_for_done_s, params = job_params(style, key)] {
             // The trial_done event reaches the worker before (or while) the recorder commits it.
             const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_for_done_s);
             for (;;) {
               const auto t = store_.trial(trial_id);
               if (!t || t->value("status", "") != store::kRunning || std::chrono::steady_clock::now() > until) break;
               std::this_thread::sleep_for(std::chrono::milliseconds(100));
             }
             auto r = make_trial_video(store_, trial_id, params);
             json j = r.to_json();
             j["media"] = "/api/trials/" + trial_id + "/media/" + r.file.filename().string();
             j.erase("file");
             return j;
           }});
  return trial_status(trial_id, style);
}

json VideoJobs::trial_status(const std::string& trial_id, VideoStyle style) {
  const std::string style_name = video_style_name(style);
  {
    std::lock_guard lock(mutex_);
    if (auto it = status_.find(trial_key(trial_id, style)); it != status_.end()) {
      json s = it->second;
      s["style"] = style_name;
      return s;
    }
  }
  // Made before this run: the style's media file (any format).
  const std::string stem = style == VideoStyle::stimulus ? "stimulus." : "video.";
  for (const auto& m : store_.media_list(trial_id))
    if (m.kind == "video" && m.name.rfind(stem, 0) == 0)
      return {{"status", "done"}, {"style", style_name}, {"mime", m.mime}, {"bytes", m.bytes},
              {"media", "/api/trials/" + trial_id + "/media/" + m.name}};
  return {{"status", "none"}, {"style", style_name}};
}

fs::path VideoJobs::survey_file(const std::string& id) const {
  if (!store::is_safe_name(id)) throw VideoError("bad survey video id '" + id + "'");
  return store_.data_dir() / "survey-videos" / (id + video_extension(params_.encoder.format));
}

json VideoJobs::request_survey(const std::vector<std::string>& trial_ids, const std::vector<std::string>& titles, VideoStyle style,
                               VideoSource source) {
  if (trial_ids.empty()) throw VideoError("a survey video needs at least one trial");
  if (trial_ids.size() > 50) throw VideoError("a survey video takes at most 50 trials");
  if (titles.size() > trial_ids.size()) throw VideoError("more titles than trials");
  for (const auto& t : titles)
    if (t.size() > 200) throw VideoError("a title is longer than 200 characters");
  for (const auto& id : trial_ids) load_timeline(store_, id);  // unknown / unfinished → error now
  if (source == VideoSource::camera)
    for (const auto& id : trial_ids)
      if (!store_.media(id, kCameraMediaName))
        throw VideoError("trial " + id + " has no camera video (record it with the dashboard's \"record camera\")");
  const std::string id = new_survey_id();
  const fs::path out = survey_file(id);
  auto params = job_params(style, "survey:" + id);
  params.source = source;
  enqueue({"survey:" + id, [this, trial_ids, titles, out, id, params] {
             auto r = render_survey_video(store_, trial_ids, titles, out, params);
             json j = r.to_json();
             j["file"] = "/api/survey-videos/" + id + "/file";
             j["trials"] = trial_ids;
             return j;
           }});
  auto s = *survey_status(id);
  s["id"] = id;
  return s;
}

std::optional<json> VideoJobs::survey_status(const std::string& id) {
  if (!store::is_safe_name(id)) return std::nullopt;
  {
    std::lock_guard lock(mutex_);
    if (auto it = status_.find("survey:" + id); it != status_.end()) {
      json s = it->second;
      s["id"] = id;
      return s;
    }
  }
  std::error_code ec;
  const auto f = survey_file(id);
  if (fs::is_regular_file(f, ec))
    return json{{"id", id}, {"status", "done"}, {"bytes", fs::file_size(f, ec)}, {"file", "/api/survey-videos/" + id + "/file"}};
  return std::nullopt;
}

json VideoJobs::request_camera(const std::string& trial_id, const fs::path& upload, double start_s, double duration_s) {
  // The upload goes when the job is done with it (or never runs).
  auto owned = std::make_shared<ScratchFile>(upload);
  if (!store::is_safe_name(trial_id) || !store_.has_trial(trial_id)) throw VideoError("no such trial '" + trial_id + "'");
  if (!(std::isfinite(start_s) && start_s >= 0)) throw VideoError("start_s must be a time >= 0 s");
  if (!(std::isfinite(duration_s) && duration_s > 0 && duration_s <= params_.max_trial_s + 10))
    throw VideoError("duration_s must be > 0 and at most video.max_trial_s + 10 s");
  const std::string key = "camera:" + trial_id;
  enqueue({key, [this, trial_id, owned, start_s, duration_s] {
             const fs::path dir = store_.data_dir() / "media" / ".video-work";
             fs::create_directories(dir);
             const fs::path tmp = dir / (trial_id + "-camera.webm");
             const auto p = trim_camera_recording(params_.encoder, owned->path(), tmp, start_s, duration_s, dir);
             store_video_media(store_, trial_id, kCameraMediaName, "video/webm", tmp);
             return json{{"media", "/api/trials/" + trial_id + "/media/" + kCameraMediaName}, {"duration_s", p.duration_s},
                         {"width", p.width}, {"height", p.height}, {"audio", p.has_audio}};
           }});
  return camera_status(trial_id);
}

json VideoJobs::camera_status(const std::string& trial_id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = status_.find("camera:" + trial_id); it != status_.end()) return it->second;
  }
  if (store::is_safe_name(trial_id))
    if (const auto m = store_.media(trial_id, kCameraMediaName))
      return {{"status", "done"}, {"bytes", m->bytes}, {"media", "/api/trials/" + trial_id + "/media/" + kCameraMediaName}};
  return {{"status", "none"}};
}

}  // namespace startle::video
