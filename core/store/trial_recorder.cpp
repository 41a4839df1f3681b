#include "core/store/trial_recorder.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>

namespace startle::store {
namespace fs = std::filesystem;
using nlohmann::json;
namespace ev = pipeline::event;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string mime_for_extension(const std::string& ext) {
  if (ext == ".wav") return "audio/wav";
  if (ext == ".flac") return "audio/flac";
  if (ext == ".ogg") return "audio/ogg";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".png") return "image/png";
  if (ext == ".mp4") return "video/mp4";
  if (ext == ".webm") return "video/webm";
  return "application/octet-stream";
}

// Stage timings arrive either as {"timings_ms": {...}} or as a flat {stage: ms} object.
std::map<std::string, double> timings_of(const json& data) {
  const json& src = data.contains("timings_ms") && data["timings_ms"].is_object() ? data["timings_ms"] : data;
  std::map<std::string, double> out;
  if (!src.is_object()) return out;
  for (auto it = src.begin(); it != src.end(); ++it)
    if (it.value().is_number()) out[it.key()] = it.value().get<double>();
  return out;
}

}  // namespace

TrialRecorder::TrialRecorder(Store& store, SessionProvider active_session)
    : store_(store), active_session_(std::move(active_session)) {}

bool TrialRecorder::record(const pipeline::TrialEvent& e) {
  if (e.trial_id.empty()) return true;  // live streams (state, audio level, live view) are not stored
  try {
    record_or_throw(e);
    return true;
  } catch (const std::exception& ex) {
    spdlog::error("store: cannot record {} of trial {}: {}", e.type, e.trial_id, ex.what());
    return false;
  }
}

void TrialRecorder::ensure_trial(const pipeline::TrialEvent& e) {
  {
    std::lock_guard lock(mutex_);
    if (open_trials_.count(e.trial_id)) return;
    open_trials_.insert(e.trial_id);
  }
  const std::string scenario = e.data.is_object() && e.data.contains("scenario") && e.data["scenario"].is_string()
                                   ? e.data["scenario"].get<std::string>()
                                   : "";
  const std::string session = active_session_ ? active_session_() : "";
  store_.begin_trial(e.trial_id, session, scenario, now_s(), e.type == ev::kTrialStarted ? e.data : json::object());
}

void TrialRecorder::copy_referenced_files(const pipeline::TrialEvent& e) {
  static const std::vector<std::string> keys = {"wav", "wav_path", "audio_path", "clip_path", "video_path",
                                                "path", "file"};
  if (!e.data.is_object()) return;
  for (const auto& key : keys) {
    if (!e.data.contains(key) || !e.data[key].is_string()) continue;
    const fs::path src = e.data[key].get<std::string>();
    std::error_code ec;
    if (src.empty() || !fs::is_regular_file(src, ec)) continue;
    const std::string ext = src.extension().string();
    const std::string mime = mime_for_extension(ext);
    std::string kind = "other", base = e.type;
    if (e.type == ev::kSpeech) kind = base = "speech";
    else if (mime.rfind("video/", 0) == 0) kind = base = "video";
    else if (key == "clip_path" || mime.rfind("audio/", 0) == 0) kind = base = "clip";
    else if (mime.rfind("image/", 0) == 0) kind = "image";
    store_.add_media_file(e.trial_id, base + ext, kind, mime, src);
  }
}

void TrialRecorder::record_or_throw(const pipeline::TrialEvent& e) {
  ensure_trial(e);
  store_.record_event(e.trial_id, e.seq, e.type, e.t, e.data);
  copy_referenced_files(e);
  const json& d = e.data;
  if (e.type == ev::kTrialStarted && d.is_object()) {
    // The fear module's state events open a trial before trial_started names its scenario.
    json fields = {{"info", d}};
    if (d.contains("scenario")) fields["scenario"] = d["scenario"];
    store_.update_trial(e.trial_id, fields);
  } else if (e.type == ev::kLoudSound && d.contains("azimuth_deg") && !d.value("ignored", false)) {
    store_.update_trial(e.trial_id, {{"azimuth_deg", d["azimuth_deg"]}});
  } else if (e.type == ev::kMotionPlanned && d.contains("fear_class")) {
    store_.update_trial(e.trial_id, {{"fear_class", d["fear_class"]}});
  } else if (e.type == ev::kVerdict) {
    json fields = json::object();
    if (d.contains("verdict")) fields["verdict"] = d["verdict"];
    else if (d.contains("object")) fields["verdict"] = d["object"];
    if (d.contains("sentence")) fields["sentence"] = d["sentence"];
    store_.update_trial(e.trial_id, fields);
  } else if (e.type == ev::kFrame && e.jpeg) {
    int view = 0;
    if (d.contains("view") && d["view"].is_number_integer()) view = d["view"].get<int>();
    else {
      std::lock_guard lock(mutex_);
      view = views_seen_[e.trial_id]++;
    }
    store_.add_media(e.trial_id, "view" + std::to_string(view) + ".jpg", "image", "image/jpeg",
                     std::string(e.jpeg->begin(), e.jpeg->end()));
  } else if (e.type == ev::kTimings) {
    store_.set_timings(e.trial_id, timings_of(d));
  } else if (e.type == ev::kTrialDone || e.type == ev::kTrialAborted) {
    if (auto t = timings_of(d); !t.empty() && d.contains("timings_ms")) store_.set_timings(e.trial_id, t);
    if (e.type == ev::kTrialDone && d.contains("verdict")) {
      store_.update_trial(e.trial_id, {{"verdict", d["verdict"]}, {"sentence", d.value("sentence", json())}});
    }
    std::string reason;
    if (d.contains("reason") && d["reason"].is_string()) reason = d["reason"].get<std::string>();
    store_.finish_trial(e.trial_id, e.type == ev::kTrialDone ? kDone : kAborted, reason, now_s());
    std::lock_guard lock(mutex_);
    open_trials_.erase(e.trial_id);
    views_seen_.erase(e.trial_id);
  }
}

}  // namespace startle::store
