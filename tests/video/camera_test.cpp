// Webcam recordings of trials (core/video/camera_recording): the kept span is cut where asked
// (checked on frames ffmpeg extracts itself, of a recording that is red for 2 s then blue), with
// its sound; the file comes without a duration in its header, as MediaRecorder's do; bad input
// is a clear error that writes nothing; the worker stores camera.webm and removes the upload;
// a survey video from the camera shows the recording letterboxed, with its sound.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/video/camera_recording.hpp"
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

bool have_ffmpeg() { return have_program("ffmpeg") && have_program("ffprobe"); }

// 4 s at 25 fps, 320x240: red for 2 s, then blue; a 440 Hz tone. Written to a pipe, so that, as
// with a browser's MediaRecorder, the WebM has no duration and no seek index.
fs::path red_then_blue(const fs::path& dir) {
  const fs::path out = dir / "webcam.webm";
  const std::string cmd =
      "ffmpeg -hide_banner -loglevel error -y -f lavfi -i color=c=red:s=320x240:r=25:d=2 "
      "-f lavfi -i color=c=blue:s=320x240:r=25:d=2 -f lavfi -i sine=frequency=440:duration=4:sample_rate=48000 "
      "-filter_complex '[0:v][1:v]concat=n=2:v=1:a=0[v]' -map '[v]' -map 2:a -c:v libvpx -b:v 500k -c:a libopus "
      "-f webm pipe:1 > '" + out.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return out;
}

double ffprobe_duration(const fs::path& f) {
  return std::atof(run_capture("ffprobe -v error -show_entries format=duration -of csv=p=0 '" + f.string() + "'").c_str());
}

std::string ffprobe_codecs(const fs::path& f) {
  return run_capture("ffprobe -v error -show_entries stream=codec_name -of csv=p=0 '" + f.string() + "'");
}

// The frame ffmpeg shows at `t_s`, decoded by ffmpeg itself (not by the code under test).
cv::Mat frame_at(const fs::path& f, double t_s, const fs::path& dir) {
  const fs::path png = dir / ("frame-" + std::to_string(static_cast<int>(t_s * 1000)) + ".png");
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -i '" + f.string() + "' -ss " + std::to_string(t_s) +
                          " -frames:v 1 '" + png.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return cv::imread(png.string());
}

bool is_red(const cv::Vec3b& p) { return p[2] > 180 && p[0] < 80 && p[1] < 80; }
bool is_blue(const cv::Vec3b& p) { return p[0] > 180 && p[2] < 80 && p[1] < 80; }
bool is_black(const cv::Vec3b& p) { return p[0] < 25 && p[1] < 25 && p[2] < 25; }

TEST(CameraRecording, KeepsTheAskedSpanWithItsSound) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("camera-trim");
  const auto in = red_then_blue(dir);
  ASSERT_EQ(ffprobe_duration(in), 0.0) << "the source should have no duration in its header, like MediaRecorder's";
  const auto out = dir / "camera.webm";
  const auto p = video::trim_camera_recording({}, in, out, 1.5, 1.2, dir);
  EXPECT_NEAR(p.duration_s, 1.2, 0.08);
  EXPECT_NEAR(ffprobe_duration(out), 1.2, 0.08);
  EXPECT_EQ(p.width, 320);
  EXPECT_EQ(p.height, 240);
  EXPECT_TRUE(p.has_audio);
  const auto codecs = ffprobe_codecs(out);
  EXPECT_NE(codecs.find("vp9"), std::string::npos) << codecs;
  EXPECT_NE(codecs.find("opus"), std::string::npos) << codecs;
  // Source 1.5–2.0 s is red, 2.0–2.7 s blue: so 0.2 s into the cut is red, 0.9 s blue.
  const auto early = frame_at(out, 0.2, dir), late = frame_at(out, 0.9, dir);
  ASSERT_FALSE(early.empty());
  ASSERT_FALSE(late.empty());
  EXPECT_TRUE(is_red(early.at<cv::Vec3b>(120, 160))) << early.at<cv::Vec3b>(120, 160);
  EXPECT_TRUE(is_blue(late.at<cv::Vec3b>(120, 160))) << late.at<cv::Vec3b>(120, 160);
  // The sound lasts as long as the picture.
  const auto sound = video::camera_audio({}, out, 16000, dir);
  ASSERT_TRUE(sound.has_value());
  EXPECT_NEAR(static_cast<double>(sound->channels.at(0).size()) / 16000, 1.2, 0.08);
}

TEST(CameraRecording, BadInputIsAClearErrorAndWritesNothing) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("camera-bad");
  const auto garbage = dir / "garbage.webm";
  std::ofstream(garbage, std::ios::binary) << std::string("\x1a\x45\xdf\xa3", 4) << std::string(20000, 'x');
  const auto out = dir / "camera.webm";
  auto error_of = [&](const fs::path& in, double start, double duration) {
    try {
      video::trim_camera_recording({}, in, out, start, duration, dir);
    } catch (const VideoError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(garbage, 0, 1).find("not a video"), std::string::npos) << error_of(garbage, 0, 1);
  const auto in = red_then_blue(dir);
  EXPECT_NE(error_of(in, 10, 1).find("no video"), std::string::npos) << "[" << error_of(in, 10, 1) << "]";
  EXPECT_NE(error_of(in, -1, 1).find("start"), std::string::npos);
  EXPECT_NE(error_of(in, 0, 0).find("duration"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".camera-"), std::string::npos) << "left behind: " << e.path();
}

TEST(CameraJobs, AnUploadIsCutStoredAsCameraWebmAndRemoved) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("camera-jobs");
  store::Store store(dir / "data");
  write_synthetic_trial(store, true, true, "trial-a");
  video::VideoParams params;
  params.encoder.threads = 1;
  video::VideoJobs jobs(store, params);
  EXPECT_EQ(jobs.camera_status("trial-a")["status"], "none");
  const auto upload = red_then_blue(dir);
  const auto queued = jobs.request_camera("trial-a", upload, 1.0, 2.5);
  EXPECT_TRUE(queued["status"] == "queued" || queued["status"] == "encoding") << queued.dump();
  jobs.wait_idle();
  const auto s = jobs.camera_status("trial-a");
  ASSERT_EQ(s["status"], "done") << s.dump();
  EXPECT_EQ(s["media"], "/api/trials/trial-a/media/camera.webm");
  EXPECT_NEAR(s["duration_s"].get<double>(), 2.5, 0.08);
  const auto media = store.media("trial-a", video::kCameraMediaName);
  ASSERT_TRUE(media.has_value());
  EXPECT_EQ(media->kind, "video");
  EXPECT_EQ(media->mime, "video/webm");
  EXPECT_NEAR(ffprobe_duration(media->path), 2.5, 0.08);
  EXPECT_FALSE(fs::exists(upload)) << "the worker removes the upload";

  // Refused now (and the upload removed): an unknown trial, a bad span. A broken file fails in
  // the worker with ffmpeg's reason, and the stored recording stays.
  const auto again = red_then_blue(dir);
  EXPECT_THROW(jobs.request_camera("nope", again, 0, 1), VideoError);
  EXPECT_FALSE(fs::exists(again));
  const auto bad_span = red_then_blue(dir);
  EXPECT_THROW(jobs.request_camera("trial-a", bad_span, 0, -1), VideoError);
  const auto broken = dir / "broken.webm";
  std::ofstream(broken, std::ios::binary) << std::string("\x1a\x45\xdf\xa3", 4) << std::string(5000, 'x');
  jobs.request_camera("trial-a", broken, 0, 1);
  jobs.wait_idle();
  const auto failed = jobs.camera_status("trial-a");
  EXPECT_EQ(failed["status"], "failed") << failed.dump();
  EXPECT_NE(failed.value("error", "").find("not a video"), std::string::npos) << failed.dump();
  EXPECT_NEAR(ffprobe_duration(store.media("trial-a", video::kCameraMediaName)->path), 2.5, 0.08);
}

TEST(CameraSurvey, ShowsTheRecordingLetterboxedWithItsSound) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const auto dir = scratch_dir("camera-survey");
  store::Store store(dir / "data");
  write_synthetic_trial(store, true, true, "trial-a");
  write_synthetic_trial(store, true, true, "trial-b");  // filmed by nobody
  const auto cut = dir / "cut.webm";
  video::trim_camera_recording({}, red_then_blue(dir), cut, 1.0, 2.0, dir);
  store.add_media_file("trial-a", video::kCameraMediaName, "video", "video/webm", cut);

  video::VideoParams params;
  params.style = video::VideoStyle::stimulus;
  params.stimulus.width = 640;  // 16:9: a 4:3 webcam gets black bars left and right
  params.stimulus.height = 360;
  params.stimulus.fps = 25;
  params.encoder.threads = 1;
  video::VideoJobs jobs(store, params);
  EXPECT_THROW(jobs.request_survey({"trial-b"}, {}, video::VideoStyle::stimulus, video::VideoSource::camera), VideoError);
  const auto survey = jobs.request_survey({"trial-a"}, {}, video::VideoStyle::stimulus, video::VideoSource::camera);
  jobs.wait_idle();
  const auto id = survey["id"].get<std::string>();
  const auto s = *jobs.survey_status(id);
  ASSERT_EQ(s["status"], "done") << s.dump();
  EXPECT_EQ(s["sound"], "camera");
  const auto file = jobs.survey_file(id);
  EXPECT_NEAR(ffprobe_duration(file), 2.0, 0.1);  // the recording's length, not the trial's 3.2 s
  const auto codecs = ffprobe_codecs(file);
  EXPECT_NE(codecs.find("opus"), std::string::npos) << codecs;
  const auto early = frame_at(file, 0.5, dir), late = frame_at(file, 1.6, dir);
  ASSERT_EQ(early.cols, 640);
  ASSERT_EQ(early.rows, 360);
  EXPECT_TRUE(is_red(early.at<cv::Vec3b>(180, 320))) << early.at<cv::Vec3b>(180, 320);
  EXPECT_TRUE(is_blue(late.at<cv::Vec3b>(180, 320))) << late.at<cv::Vec3b>(180, 320);
  // 320x240 scaled to 480x360 in the middle of 640: 80 px bars.
  EXPECT_TRUE(is_black(early.at<cv::Vec3b>(180, 40))) << early.at<cv::Vec3b>(180, 40);
  EXPECT_TRUE(is_red(early.at<cv::Vec3b>(180, 100))) << early.at<cv::Vec3b>(180, 100);
  const auto sound = video::camera_audio({}, file, 16000, dir);
  ASSERT_TRUE(sound.has_value());
  double energy = 0;
  for (float x : sound->channels.at(0)) energy += x * x;
  EXPECT_GT(energy / sound->channels.at(0).size(), 0.002) << "the webcam's tone is the survey's sound";
}

}  // namespace
}  // namespace startle::test
