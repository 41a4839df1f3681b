// Trial videos: the stored trial's timeline, frame counts, where the sounds land in the track
// (cross-correlation against the sources, before and after encoding), the encoded file's
// duration and streams (ffprobe), the background worker, the survey video and bad input.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>

#include "core/audio/audio_io.hpp"
#include "core/kinematics/nao_model.hpp"
#include "core/video/audio_mix.hpp"
#include "core/video/frame_renderer.hpp"
#include "core/video/trial_audio.hpp"
#include "core/video/trial_timeline.hpp"
#include "core/video/trial_video.hpp"
#include "core/video/video_error.hpp"
#include "core/video/video_jobs.hpp"
#include "tests/support/test_env.hpp"
#include "tests/video/programs.hpp"
#include "tests/video/synthetic_trial.hpp"

namespace startle::test {
namespace {
namespace fs = std::filesystem;
using video::VideoError;

video::VideoParams small_params() {
  video::VideoParams p;
  p.width = 320;
  p.height = 240;
  p.audio_rate = 16000;
  p.title_card_s = 1.0;
  p.encoder.threads = 1;
  return p;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const VideoError& e) {
    return e.what();
  }
  return "";
}

TEST(VideoTimeline, EventTimesFromTheStoredTrial) {
  store::Store store(scratch_dir("video-timeline"));
  const auto s = write_synthetic_trial(store);
  const auto tl = video::load_timeline(store, s.id);
  EXPECT_DOUBLE_EQ(tl.duration_s, s.duration_s);
  ASSERT_EQ(tl.views.size(), 3u);
  EXPECT_NEAR(tl.views[0].captured_t, 0.6, 1e-9);  // the capture's robot time, not the publish time
  EXPECT_NEAR(tl.views[2].yaw_deg, 55, 1e-9);
  EXPECT_NEAR(tl.views[1].detected_t, 1.25, 1e-9);
  ASSERT_EQ(tl.views[0].boxes.size(), 1u);
  EXPECT_NEAR(tl.clip_start_t, s.clip_start_t, 1e-9);
  EXPECT_NEAR(tl.speech_start_t, s.speech_t - s.speech_duration_s, 1e-9);
  EXPECT_EQ(tl.verdict, "dog");
  // Yaw interpolates the measured samples: halfway between 10° (0.125 s) and 20° (0.25 s).
  EXPECT_NEAR(tl.yaw_deg_at(0.1875), 15, 1e-9);
  EXPECT_NEAR(tl.yaw_deg_at(10), 55, 1e-9);
}

// A re-aimed turn (sound_direction): the video draws the sound where the robot finally looked.
TEST(VideoTimeline, AReaimedTurnMovesTheSoundsDirection) {
  store::Store store(scratch_dir("video-timeline-reaim"));
  const auto s = write_synthetic_trial(store);
  EXPECT_NEAR(video::load_timeline(store, s.id).azimuth_deg, 40, 1e-9);
  store.record_event(s.id, 1000, "sound_direction", 0.2,
                     {{"azimuth_deg", 55.0}, {"world_azimuth_deg", 55.0}, {"reaimed_from_deg", 40.0}, {"confidence", 0.8}});
  EXPECT_NEAR(video::load_timeline(store, s.id).azimuth_deg, 55, 1e-9);
}

TEST(VideoTiming, FrameCountIsDurationTimesFpsWithinOneFrame) {
  for (int fps : {25, 30})
    for (double d : {0.04, 1.0, 3.2, 7.77, 41.3}) {
      const int n = video::frame_count(d, fps);
      EXPECT_LE(std::fabs(n - d * fps), 1.0) << d << " s at " << fps;
      EXPECT_LE(std::fabs(static_cast<double>(n) / fps - d), 0.5 / fps + 1e-12);
    }
  EXPECT_THROW(video::frame_count(0, 25), VideoError);
  EXPECT_THROW(video::frame_count(-1, 25), VideoError);
}

TEST(VideoAudio, MixPlacesEachCueAtItsTime) {
  const int rate = 8000;
  const auto a = noise_burst(2000, 1, 0.3f), b = noise_burst(3000, 2, 0.3f);
  std::vector<video::AudioCue> cues = {{{rate, {a}}, 0.5, 1.0f}, {{16000, {b}}, 1.75, 1.0f}};  // b resampled
  const auto track = video::mix_track(rate, 3.0, cues);
  ASSERT_EQ(track.size(), 24000u);
  EXPECT_EQ(best_lag(track, a, 4000, 400), 4000);
  // b was at 16 kHz: compare against its own resampled copy.
  const auto b8 = audio::resample({16000, {b}}, rate).channels.front();
  EXPECT_NEAR(best_lag(track, b8, 14000, 400), 14000, 1);
  // Before and after the cues the track is silent.
  EXPECT_EQ(track[100], 0.0f);
  EXPECT_EQ(track[23999], 0.0f);
}

TEST(VideoAudio, LoudSumIsScaledNotClipped) {
  std::vector<float> ones(1000, 0.8f);
  const auto track = video::mix_track(8000, 1.0, {{{8000, {ones}}, 0.0, 1.0f}, {{8000, {ones}}, 0.0, 1.0f}});
  float peak = 0;
  for (float v : track) peak = std::max(peak, std::fabs(v));
  EXPECT_NEAR(peak, 0.99f, 1e-6);
}

TEST(VideoAudio, OnsetOfACleanSource) {
  std::vector<float> x(16000, 0.0f);
  for (std::size_t i = 4000; i < 8000; ++i) x[i] = (i % 2 ? 0.5f : -0.5f);
  EXPECT_NEAR(static_cast<double>(video::onset_sample(x, 16000)), 4000.0, 80.0);  // one 5 ms window
}

TEST(VideoAudio, TrialCuesAtTheirEventTimes) {
  const auto dir = scratch_dir("video-cues");
  store::Store store(dir);
  const auto s = write_synthetic_trial(store);
  const auto tl = video::load_timeline(store, s.id);
  const auto a = video::trial_audio(tl, {}, dir);
  EXPECT_EQ(a.sound_origin, "captured clip");
  EXPECT_EQ(a.speech_origin, "stored speech");
  const auto track = video::mix_track(s.rate, tl.duration_s, a.cues);
  const std::size_t pre = static_cast<std::size_t>(0.3 * s.rate);
  const std::vector<float> clip_ref(s.clip.begin() + static_cast<long>(pre), s.clip.begin() + static_cast<long>(pre + 4000));
  EXPECT_EQ(best_lag(track, clip_ref, 0, 800), 0);  // the clip's onset at t = 0
  const std::vector<float> speech_ref(s.speech.begin(), s.speech.begin() + 4000);
  EXPECT_EQ(best_lag(track, speech_ref, static_cast<long>(1.9 * s.rate), 800), static_cast<long>(1.9 * s.rate));
}

TEST(VideoAudio, ScenarioSoundAlignedOnItsOnsetWhenNoClipIsStored) {
  const auto dir = scratch_dir("video-scenario-sound");
  // The scenario's recording: 0.25 s of silence, then the sound.
  const int rate = 16000;
  std::vector<float> src(static_cast<std::size_t>(0.25 * rate), 0.0f);
  const auto burst = noise_burst(static_cast<std::size_t>(0.5 * rate), 5, 0.3f);
  src.insert(src.end(), burst.begin(), burst.end());
  fs::create_directories(dir / "scenarios");
  audio::write_wav(dir / "scenarios" / "bang.wav", {rate, {src}}, audio::SampleFormat::float32);
  std::ofstream(dir / "scenarios" / "synth.json")
      << R"({"name": "synth", "sound": {"file": "bang.wav", "class": "dog_bark", "azimuth_deg": 40, "gain_db": -6.0206},
             "scene": {"objects": []}, "expected_verdict": "dog"})";
  store::Store store(dir / "data");
  const auto s = write_synthetic_trial(store, true, false, "trial-scn", "synth");
  const auto tl = video::load_timeline(store, s.id);
  EXPECT_EQ(tl.scenario, "synth");  // from trial_started: the row was opened before it
  const auto a = video::trial_audio(tl, {dir / "nowhere", dir / "scenarios"}, dir);
  ASSERT_NE(a.sound_origin.find("scenario"), std::string::npos) << a.sound_origin;
  ASSERT_EQ(a.cues.size(), 2u);
  EXPECT_NEAR(a.cues[0].gain, 0.5f, 1e-3);
  const auto track = video::mix_track(rate, tl.duration_s, a.cues);
  const std::vector<float> ref(burst.begin(), burst.begin() + 4000);
  EXPECT_EQ(best_lag(track, ref, 0, 800), 0);  // the sound's onset at the trial's t = 0
  // Without the scenario's folder: no triggering sound, only the speech, and that is said.
  const auto none = video::trial_audio(tl, {dir / "nowhere"}, dir);
  EXPECT_EQ(none.sound_origin, "");
  EXPECT_EQ(none.cues.size(), 1u);
}

TEST(VideoFrames, RendersEveryStage) {
  store::Store store(scratch_dir("video-frames"));
  const auto s = write_synthetic_trial(store);
  const auto tl = video::load_timeline(store, s.id);
  video::FrameRenderer r(tl, kinematics::nao_model_default(), 320, 240);
  const cv::Mat early = r.render(0.0), mid = r.render(1.0), late = r.render(2.5);
  for (const auto& f : {early, mid, late}) {
    EXPECT_EQ(f.cols, 320);
    EXPECT_EQ(f.rows, 240);
    EXPECT_EQ(f.type(), CV_8UC3);
  }
  // Different arms, views and captions make different pictures.
  EXPECT_GT(cv::norm(early, mid, cv::NORM_L1), 0);
  EXPECT_GT(cv::norm(mid, late, cv::NORM_L1), 0);
  EXPECT_THROW(video::FrameRenderer(tl, kinematics::nao_model_default(), 321, 240), VideoError);
}

TEST(VideoBadInput, TrialWithoutMediaOrUnfinishedOrUnknown) {
  store::Store store(scratch_dir("video-bad"));
  write_synthetic_trial(store, false, true, "no-views");
  EXPECT_NE(error_of([&] { video::load_timeline(store, "no-views"); }).find("no stored camera view"), std::string::npos);
  EXPECT_NE(error_of([&] { video::load_timeline(store, "nope"); }).find("no such trial"), std::string::npos);
  EXPECT_NE(error_of([&] { video::load_timeline(store, "../etc"); }).find("bad trial id"), std::string::npos);
  store.begin_trial("running", "", "", 1.0, {});
  EXPECT_NE(error_of([&] { video::load_timeline(store, "running"); }).find("only completed trials"), std::string::npos);
  // A corrupt view image is reported, not rendered.
  write_synthetic_trial(store, true, true, "bad-jpeg");
  store.add_media("bad-jpeg", "view1.jpg", "image", "image/jpeg", "not a jpeg");
  const auto tl = video::load_timeline(store, "bad-jpeg");
  EXPECT_NE(error_of([&] { video::FrameRenderer(tl, kinematics::nao_model_default(), 320, 240); }).find("cannot read the view"),
            std::string::npos);
}

TEST(VideoBadInput, AbsurdStoredNumbersAreIgnoredNotDrawn) {
  store::Store store(scratch_dir("video-absurd"));
  const auto s = write_synthetic_trial(store, true, true, "absurd");
  store.record_event(s.id, 900, "detections", 1.5,
                     {{"view", 0}, {"boxes", nlohmann::json::array({{{"label", "x"}, {"box", {1e300, -1e300, 5, 5}}},
                                                                    {{"label", "y"}, {"box", {10, 10, 5, 5}}}})}});
  store.record_event(s.id, 901, "joints", 1.5, {{"angles", {{"HeadYaw", 1e308}, {"LShoulderPitch", 0.5}}}});
  store.record_event(s.id, 902, "frame", 0.7, {{"view", 1e300}, {"head_yaw_deg", 1e300}, {"t_s", -1e300}});
  const auto tl = video::load_timeline(store, s.id);
  ASSERT_EQ(tl.views[0].boxes.size(), 1u);  // only the sane box
  EXPECT_EQ(tl.views[0].boxes[0].label, "y");
  video::FrameRenderer r(tl, kinematics::nao_model_default(), 320, 240);
  for (double t : {0.0, 1.5, 3.0}) EXPECT_EQ(r.render(t).cols, 320);
  const auto track = video::mix_track(8000, 1.0, {{{8000, {std::vector<float>(100, 0.5f)}}, 1e300, 1.0f}});
  EXPECT_EQ(track.size(), 8000u);
}

TEST(VideoBadInput, MissingOrFailingFfmpegIsAClearError) {
  const auto dir = scratch_dir("video-ffmpeg");
  store::Store store(dir);
  const auto s = write_synthetic_trial(store);
  auto p = small_params();
  p.encoder.program = (dir / "no-such-ffmpeg").string();
  auto e = error_of([&] { video::render_trial_video(store, s.id, dir / "a.webm", p); });
  EXPECT_NE(e.find("cannot run the video encoder"), std::string::npos) << e;
  p.encoder.program = "startle-no-such-ffmpeg";
  e = error_of([&] { video::render_trial_video(store, s.id, dir / "a.webm", p); });
  EXPECT_NE(e.find("install the Debian ffmpeg package"), std::string::npos) << e;
  // An encoder that exits at once: the frame pipe breaks, which must not kill the process.
  p.encoder.program = "false";
  e = error_of([&] { video::render_trial_video(store, s.id, dir / "a.webm", p); });
  EXPECT_TRUE(e.find("ffmpeg stopped reading") != std::string::npos || e.find("ffmpeg failed") != std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir / "a.webm"));
  p.encoder.program = "ffmpeg";
  p.encoder.format = "avi";
  EXPECT_NE(error_of([&] { video::render_trial_video(store, s.id, dir / "a.avi", p); }).find("unknown video format"),
            std::string::npos);
}

struct Probe {
  double duration = 0;
  int video_streams = 0, audio_streams = 0;
  std::string codecs;
};

Probe probe(const fs::path& file) {
  Probe p;
  const auto out = run_capture("ffprobe -v error -show_entries stream=codec_type,codec_name:format=duration -of csv=p=0 '" +
                               file.string() + "'");
  std::stringstream ss(out);
  std::string line;
  while (std::getline(ss, line)) {
    if (line.find("video") != std::string::npos) ++p.video_streams;
    else if (line.find("audio") != std::string::npos) ++p.audio_streams;
    else if (!line.empty()) p.duration = std::atof(line.c_str());
    p.codecs += line + ";";
  }
  return p;
}

std::vector<float> decoded_audio(const fs::path& file, const fs::path& wav, int rate) {
  const std::string cmd = "ffmpeg -v error -y -i '" + file.string() + "' -ac 1 -ar " + std::to_string(rate) + " '" + wav.string() + "'";
  if (std::system(cmd.c_str()) != 0) return {};
  return audio::read_audio(wav).channels.at(0);
}

TEST(VideoEncode, StoredTrialVideoHasItsDurationAndSoundsInPlace) {
  if (!have_program("ffmpeg") || !have_program("ffprobe")) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("video-encode");
  store::Store store(dir);
  const auto s = write_synthetic_trial(store);
  const auto r = video::make_trial_video(store, s.id, small_params());
  EXPECT_EQ(r.frames, video::frame_count(s.duration_s, 25));
  const auto media = store.media(s.id, "video.webm");
  ASSERT_TRUE(media.has_value());
  EXPECT_EQ(media->kind, "video");
  EXPECT_EQ(media->mime, "video/webm");
  const auto pr = probe(media->path);
  EXPECT_EQ(pr.video_streams, 1) << pr.codecs;
  EXPECT_EQ(pr.audio_streams, 1) << pr.codecs;
  EXPECT_NE(pr.codecs.find("vp9"), std::string::npos);
  EXPECT_NE(pr.codecs.find("opus"), std::string::npos);
  EXPECT_NEAR(pr.duration, s.duration_s, 0.05 * s.duration_s);
  // The sounds survive encoding at their times (Opus: within 2 ms).
  const auto track = decoded_audio(media->path, dir / "decoded.wav", s.rate);
  const std::size_t pre = static_cast<std::size_t>(0.3 * s.rate);
  const std::vector<float> clip_ref(s.clip.begin() + static_cast<long>(pre), s.clip.begin() + static_cast<long>(pre + 4000));
  EXPECT_NEAR(best_lag(track, clip_ref, 0, 800), 0, 32);
  const std::vector<float> speech_ref(s.speech.begin(), s.speech.begin() + 4000);
  EXPECT_NEAR(best_lag(track, speech_ref, static_cast<long>(1.9 * s.rate), 800), 1.9 * s.rate, 32);
}

TEST(VideoEncode, Mp4IsFaststartH264Aac) {
  if (!have_program("ffmpeg") || !have_program("ffprobe")) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("video-mp4");
  store::Store store(dir);
  const auto s = write_synthetic_trial(store);
  auto p = small_params();
  p.encoder.format = "mp4";
  const auto r = video::render_trial_video(store, s.id, dir / "t.mp4", p);
  const auto pr = probe(r.file);
  EXPECT_NE(pr.codecs.find("h264"), std::string::npos) << pr.codecs;
  EXPECT_NE(pr.codecs.find("aac"), std::string::npos) << pr.codecs;
  // faststart: the index (moov) comes before the media data (mdat).
  std::ifstream in(r.file, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  EXPECT_LT(head.find("moov"), head.find("mdat"));
}

TEST(VideoJobs, BackgroundTrialAndSurveyVideos) {
  if (!have_program("ffmpeg") || !have_program("ffprobe")) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("video-jobs");
  store::Store store(dir);
  const auto a = write_synthetic_trial(store, true, true, "trial-a");
  const auto b = write_synthetic_trial(store, true, false, "trial-b");  // no clip: speech only
  video::VideoJobs jobs(store, small_params());
  EXPECT_EQ(jobs.trial_status("trial-a")["status"], "none");
  const auto queued = jobs.request_trial("trial-a");
  EXPECT_TRUE(queued["status"] == "queued" || queued["status"] == "encoding");
  const auto survey = jobs.request_survey({"trial-a", "trial-b"}, {"First video"});
  jobs.wait_idle();
  const auto ts = jobs.trial_status("trial-a");
  ASSERT_EQ(ts["status"], "done") << ts.dump();
  EXPECT_EQ(ts["media"], "/api/trials/trial-a/media/video.webm");
  const auto ss = jobs.survey_status(survey["id"].get<std::string>());
  ASSERT_TRUE(ss.has_value());
  ASSERT_EQ((*ss)["status"], "done") << ss->dump();
  // Two title cards of 1 s and the two trials, frame-exact.
  const int frames = 2 * video::frame_count(1.0, 25) + video::frame_count(a.duration_s, 25) + video::frame_count(b.duration_s, 25);
  EXPECT_EQ((*ss)["frames"], frames);
  const auto pr = probe(jobs.survey_file(survey["id"].get<std::string>()));
  EXPECT_EQ(pr.audio_streams, 1);
  EXPECT_NEAR(pr.duration, frames / 25.0, 0.05);
  // Errors are answered at request time.
  EXPECT_THROW(jobs.request_trial("nope"), VideoError);
  EXPECT_THROW(jobs.request_survey({}, {}), VideoError);
  EXPECT_THROW(jobs.request_survey({"trial-a"}, {"x", "y"}), VideoError);
  EXPECT_FALSE(jobs.survey_status("sv-unknown").has_value());
}

}  // namespace
}  // namespace startle::test
