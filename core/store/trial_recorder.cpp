#include "core/store/trial_recorder.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>

namespace startle::store {
namespace fs = std::filesystem;
using nlohmann::json;
namespace ev = pipeline::event;
namespace payload = pipeline::payload;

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

// The numeric stage timings (the per-view lists are in the stored events).
std::map<std::string, double> timings_of(const json& src) {
  std::map<std::string, double> out;
  if (!src.is_object()) return out;
  for (auto it = src.begin(); it != src.end(); ++it)
    if (it.value().is_number()) out[it.key()] = it.value().get<double>();
  return out;
}

}  // namespace

TrialRecorder::TrialRecorder(Store& store, SessionProvider active_session)
    : store_(store), active_session_(std::move(active_session)) {}

bool TrialRecorder::record(const pipeline::TrialEvent& e, const json& data) {
  if (e.trial_id.empty()) return true;  // live streams (state, audio level, live view) are not stored
  try {
    record_or_throw(e, data);
    return true;
  } catch (const std::exception& ex) {
    spdlog::error("store: cannot record {} of trial {}: {}", e.type, e.trial_id, ex.what());
    return false;
  }
}

void TrialRecorder::ensure_trial(const pipeline::TrialEvent& e, const json& data) {
  {
    std::lock_guard lock(mutex_);
    if (open_trials_.count(e.trial_id)) return;
    open_trials_.insert(e.trial_id);
  }
  const auto* started = e.as<payload::TrialStarted>();
  const std::string session = active_session_ ? active_session_() : "";
  store_.begin_trial(e.trial_id, session, started ? started->scenario : "", now_s(), started ? data : json::object());
}

void TrialRecorder::copy_media(const pipeline::TrialEvent& e) {
  // The files a trial wrote and names: the speech NAO said and the clip it heard.
  std::string path, kind;
  if (const auto* s = e.as<payload::Speech>()) path = s->wav, kind = "speech";
  else if (const auto* c = e.as<payload::SoundClasses>()) path = c->clip_path, kind = "clip";
  if (path.empty()) return;
  const fs::path src = path;
  std::error_code ec;
  if (!fs::is_regular_file(src, ec)) return;
  const std::string ext = src.extension().string();
  store_.add_media_file(e.trial_id, kind + ext, kind, mime_for_extension(ext), src);
}

void TrialRecorder::record_or_throw(const pipeline::TrialEvent& e, const json& data) {
  ensure_trial(e, data);
  store_.record_event(e.trial_id, e.seq, e.type, e.t, data);
  copy_media(e);
  if (const auto* started = e.as<payload::TrialStarted>()) {
    // The fear module's state events open a trial before trial_started names its scenario.
    store_.update_trial(e.trial_id, {{"info", data}, {"scenario", started->scenario}});
  } else if (const auto* sound = e.as<payload::SoundOnset>()) {
    if (!sound->ignored && !sound->queued) store_.update_trial(e.trial_id, {{"azimuth_deg", sound->sound.azimuth_deg}});
  } else if (const auto* motion = e.as<payload::MotionPlanned>()) {
    store_.update_trial(e.trial_id, {{"fear_class", motion->fear_class}});
  } else if (const auto* verdict = e.as<payload::Verdict>()) {
    store_.update_trial(e.trial_id, {{"verdict", verdict->verdict.label()}, {"sentence", verdict->sentence}});
  } else if (const auto* frame = e.as<payload::Frame>(); frame && e.jpeg) {
    int view = frame->view;
    if (view < 0) {
      std::lock_guard lock(mutex_);
      view = views_seen_[e.trial_id]++;
    }
    store_.add_media(e.trial_id, "view" + std::to_string(view) + ".jpg", "image", "image/jpeg",
                     std::string(e.jpeg->begin(), e.jpeg->end()));
  } else if (const auto* timings = e.as<payload::Timings>()) {
    store_.set_timings(e.trial_id, timings_of(timings->timings.to_json()));
  } else if (e.type == ev::kTrialDone || e.type == ev::kTrialAborted) {
    std::string reason;
    if (const auto* done = e.as<payload::TrialDone>()) {
      store_.set_timings(e.trial_id, timings_of(done->timings.to_json()));
      store_.update_trial(e.trial_id, {{"verdict", done->verdict}, {"sentence", done->sentence}});
    } else if (const auto* aborted = e.as<payload::TrialAborted>()) {
      reason = aborted->reason;
    }
    store_.finish_trial(e.trial_id, e.type == ev::kTrialDone ? kDone : kAborted, reason, now_s());
    std::lock_guard lock(mutex_);
    open_trials_.erase(e.trial_id);
    views_seen_.erase(e.trial_id);
  }
}

}  // namespace startle::store
