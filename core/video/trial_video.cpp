#include "core/video/trial_video.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>

#include "core/audio/audio_io.hpp"
#include "core/video/camera_recording.hpp"
#include "core/kinematics/nao_model.hpp"
#include "core/video/frame_renderer.hpp"
#include "core/video/scratch_file.hpp"
#include "core/video/trial_audio.hpp"
#include "core/video/trial_timeline.hpp"
#include "core/video/video_error.hpp"

namespace startle::video {
namespace fs = std::filesystem;

int frame_count(double duration_s, int fps) {
  if (!(duration_s > 0) || fps < 1) throw VideoError("a video needs a positive duration and frame rate");
  return std::max(1, static_cast<int>(std::lround(duration_s * fps)));
}

nlohmann::json VideoResult::to_json() const {
  return {{"file", file.string()}, {"mime", mime}, {"duration_s", duration_s}, {"trial_duration_s", trial_duration_s},
          {"frames", frames}, {"encode_s", encode_s}, {"sound", sound_origin}, {"speech", speech_origin}, {"style", style},
          {"width", width}, {"height", height}, {"fps", fps},
          {"encode_s_per_video_s", duration_s > 0 ? encode_s / duration_s : 0.0}};
}

std::string video_style_name(VideoStyle style) { return style == VideoStyle::stimulus ? "stimulus" : "analysis"; }

VideoStyle parse_video_style(const std::string& name) {
  if (name == "analysis") return VideoStyle::analysis;
  if (name == "stimulus") return VideoStyle::stimulus;
  throw VideoError("video style must be analysis or stimulus, not '" + name + "'");
}

std::string video_source_name(VideoSource source) { return source == VideoSource::camera ? "camera" : "render"; }

VideoSource parse_video_source(const std::string& name) {
  if (name == "render") return VideoSource::render;
  if (name == "camera") return VideoSource::camera;
  throw VideoError("video source must be render or camera, not '" + name + "'");
}

std::string trial_video_media_name(const VideoParams& params) {
  return (params.style == VideoStyle::stimulus ? "stimulus" : "video") + video_extension(params.encoder.format);
}

namespace {

// One segment of the output: a title card or a trial, with its part of the sound track.
struct Segment {
  std::string title;
  std::vector<std::string> subtitle;
  const TrialTimeline* trial = nullptr;
  std::filesystem::path camera;  // set: the trial's webcam recording instead of its rendering
  double duration_s = 0;
  int frames = 0;
};

kinematics::NaoModel model_of(const VideoParams& p) {
  return p.nao_model.empty() ? kinematics::nao_model_default() : kinematics::load_nao_model(p.nao_model);
}

// A scratch folder next to the output, removed when done.
struct ScratchDir {
  fs::path path;
  explicit ScratchDir(const fs::path& near) {
    static std::atomic<int> counter{0};
    path = near / (".video-tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

VideoResult encode_segments(std::vector<Segment>& segments, const fs::path& out, const VideoParams& params) {
  const auto wall = std::chrono::steady_clock::now();
  const bool stimulus = params.style == VideoStyle::stimulus;
  const int fps = stimulus ? params.stimulus.fps : params.fps;
  const int width = stimulus ? params.stimulus.width : params.width;
  const int height = stimulus ? params.stimulus.height : params.height;
  if (fps < 25 || fps > 30) throw VideoError("video fps must be 25..30");
  if (width % 2 || height % 2 || width < 320 || height < 240) throw VideoError("video width and height must be even, at least 320x240");
  video_mime(params.encoder.format);
  std::error_code ec;
  fs::create_directories(out.parent_path().empty() ? fs::path(".") : out.parent_path(), ec);
  if (ec) throw VideoError("cannot create " + out.parent_path().string() + ": " + ec.message());
  ScratchDir scratch(out.parent_path().empty() ? fs::path(".") : out.parent_path());

  VideoResult result;
  // The sound track: each segment's cues shifted to where the segment starts.
  std::vector<AudioCue> cues;
  int total_frames = 0;
  for (auto& s : segments) {
    s.frames = frame_count(s.duration_s, fps);
    const double start = static_cast<double>(total_frames) / fps;
    if (s.trial && !s.camera.empty()) {
      if (auto sound = camera_audio(params.encoder, s.camera, params.audio_rate, scratch.path))
        cues.push_back({std::move(*sound), start, 1.0f});
      result.sound_origin = "camera";
      result.speech_origin = "camera";
      result.trial_duration_s += s.duration_s;
    } else if (s.trial) {
      auto a = trial_audio(*s.trial, params.scenario_dirs, scratch.path);
      for (auto& c : a.cues) {
        c.start_s += start;
        cues.push_back(std::move(c));
      }
      result.sound_origin = a.sound_origin;
      result.speech_origin = a.speech_origin;
      result.trial_duration_s += s.trial->duration_s;
    }
    total_frames += s.frames;
  }
  result.frames = total_frames;
  result.duration_s = static_cast<double>(total_frames) / fps;
  result.style = video_style_name(params.style);
  result.width = width;
  result.height = height;
  result.fps = fps;
  audio::AudioClip track;
  track.sample_rate = params.audio_rate;
  track.channels = {mix_track(params.audio_rate, result.duration_s, cues)};
  const fs::path wav = scratch.path / "track.wav";
  audio::write_wav(wav, track);

  FfmpegEncoder enc(params.encoder, out, width, height, fps, wav);
  const auto model = model_of(params);
  int written = 0;
  auto check = [&] {
    if (params.cancel && params.cancel->load()) throw VideoError("video rendering cancelled");
    if (params.on_progress) params.on_progress(static_cast<double>(written) / total_frames);
  };
  for (const auto& s : segments) {
    check();
    if (s.trial && !s.camera.empty()) {
      CameraFrames camera(s.camera, width, height);
      for (int i = 0; i < s.frames; ++i) {
        if (i % 25 == 0) check();
        enc.write(camera.at(static_cast<double>(i) / fps));
        ++written;
      }
    } else if (s.trial && stimulus) {
      const StimulusRenderer renderer(*s.trial, model, params.stimulus);
      for (int i = 0; i < s.frames; ++i) {
        if (i % 25 == 0) check();
        enc.write(renderer.render(static_cast<double>(i) / fps));
        ++written;
      }
    } else if (s.trial) {
      FrameRenderer renderer(*s.trial, model, width, height);
      for (int i = 0; i < s.frames; ++i) {
        if (i % 25 == 0) check();
        enc.write(renderer.render(static_cast<double>(i) / fps));
        ++written;
      }
    } else {
      const cv::Mat card = render_title_card(width, height, s.title, s.subtitle);
      for (int i = 0; i < s.frames; ++i) enc.write(card);
      written += s.frames;
    }
  }
  enc.finish();
  result.file = out;
  result.mime = video_mime(params.encoder.format);
  result.encode_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  return result;
}

// The trial's stored webcam recording; VideoError naming the trial when it has none.
fs::path camera_file(store::Store& store, const std::string& trial_id) {
  const auto m = store.media(trial_id, kCameraMediaName);
  if (!m || !fs::is_regular_file(m->path))
    throw VideoError("trial " + trial_id + " has no camera video (record it with the dashboard's \"record camera\")");
  return m->path;
}

TrialTimeline checked_timeline(store::Store& store, const std::string& id, const VideoParams& params) {
  auto tl = load_timeline(store, id);
  if (tl.duration_s > params.max_trial_s)
    throw VideoError("trial " + id + " lasts " + std::to_string(tl.duration_s) + " s, more than video.max_trial_s");
  return tl;
}

}  // namespace

VideoResult render_trial_video(store::Store& store, const std::string& trial_id, const fs::path& out,
                               const VideoParams& params) {
  const auto tl = checked_timeline(store, trial_id, params);
  std::vector<Segment> segments(1);
  segments[0].trial = &tl;
  segments[0].duration_s = tl.duration_s;
  return encode_segments(segments, out, params);
}

VideoResult make_trial_video(store::Store& store, const std::string& trial_id, const VideoParams& params) {
  const auto tl = checked_timeline(store, trial_id, params);  // fails before any file is touched
  const std::string name = trial_video_media_name(params);
  const fs::path dir = store.data_dir() / "media" / ".video-work";
  const fs::path tmp = dir / (trial_id + video_extension(params.encoder.format));
  auto r = render_trial_video(store, trial_id, tmp, params);
  r.file = store_video_media(store, trial_id, name, r.mime, tmp).path;
  return r;
}

store::MediaInfo store_video_media(store::Store& store, const std::string& trial_id, const std::string& name,
                                   const std::string& mime, const fs::path& made) {
  const ScratchFile remove(made);
  return store.add_media_file(trial_id, name, "video", mime, made);
}

VideoResult render_survey_video(store::Store& store, const std::vector<std::string>& trial_ids,
                                const std::vector<std::string>& titles, const fs::path& out, const VideoParams& params) {
  if (trial_ids.empty()) throw VideoError("a survey video needs at least one trial");
  if (trial_ids.size() > 50) throw VideoError("a survey video takes at most 50 trials");
  if (titles.size() > trial_ids.size()) throw VideoError("more titles than trials");
  if (!(params.title_card_s >= 0.5 && params.title_card_s <= 10)) throw VideoError("title card length must be 0.5..10 s");
  std::vector<TrialTimeline> timelines;
  for (const auto& id : trial_ids) timelines.push_back(checked_timeline(store, id, params));
  const fs::path scratch_dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  std::vector<Segment> segments;
  const bool neutral = params.style == VideoStyle::stimulus;
  for (std::size_t i = 0; i < timelines.size(); ++i) {
    Segment card;
    if (neutral) {
      card.title = i < titles.size() ? titles[i] : "";
    } else {
      card.title = i < titles.size() && !titles[i].empty() ? titles[i] : "Trial " + std::to_string(i + 1);
      card.subtitle = {timelines[i].scenario.empty() ? "trial " + timelines[i].id : "scenario " + timelines[i].scenario};
    }
    card.duration_s = params.title_card_s;
    if (!neutral || !card.title.empty()) segments.push_back(card);
    Segment trial;
    trial.trial = &timelines[i];
    trial.duration_s = timelines[i].duration_s;
    if (params.source == VideoSource::camera) {
      trial.camera = camera_file(store, trial_ids[i]);
      trial.duration_s = probe_video(params.encoder, trial.camera, scratch_dir).duration_s;
      if (!(trial.duration_s > 0)) throw VideoError("trial " + trial_ids[i] + "'s camera video is empty");
    }
    segments.push_back(trial);
  }
  return encode_segments(segments, out, params);
}

}  // namespace startle::video
