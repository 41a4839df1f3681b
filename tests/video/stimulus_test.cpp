// The stimulus style: ray-capsule hits against a brute-force march of the capsule's distance
// field, a rendered sphere's outline against its analytic projection, NAO's posed capsules
// against the arm forward kinematics, frames that change where (and only where) the robot moves,
// and the encoded stimulus video: 1280x720 at 30 fps, H.264 + AAC, as long as the trial, with
// no text a text recogniser can read (while it reads the analysis style's captions).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <thread>

#include "core/kinematics/arm_fk.hpp"
#include "core/video/capsule_raster.hpp"
#include "core/video/nao_body.hpp"
#include "core/video/stimulus_renderer.hpp"
#include "core/video/trial_timeline.hpp"
#include "core/video/trial_video.hpp"
#include "core/video/video_jobs.hpp"
#include "tests/support/test_env.hpp"
#include "tests/video/programs.hpp"
#include "tests/video/synthetic_trial.hpp"

namespace startle::test {
namespace {
namespace fs = std::filesystem;
namespace kin = startle::kinematics;
using Eigen::Vector3d;

double segment_distance(const Vector3d& p, const video::Capsule& c) {
  const Vector3d ba = c.b - c.a;
  const double s = ba.squaredNorm() < 1e-18 ? 0.0 : std::clamp((p - c.a).dot(ba) / ba.squaredNorm(), 0.0, 1.0);
  return (p - (c.a + s * ba)).norm() - c.radius;
}

// The first crossing of the distance field's zero along the ray, by small steps then bisection.
std::optional<double> marched_hit(const Vector3d& o, const Vector3d& d, const video::Capsule& c) {
  const double step = 2e-4;
  double prev = segment_distance(o, c);
  for (double t = step; t < 5.0; t += step) {
    const double now = segment_distance(o + t * d, c);
    if (prev > 0 && now <= 0) {
      double lo = t - step, hi = t;
      for (int k = 0; k < 40; ++k) {
        const double mid = 0.5 * (lo + hi);
        (segment_distance(o + mid * d, c) > 0 ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    }
    prev = now;
  }
  return std::nullopt;
}

// Words of three or more letters/digits that tesseract reads in an image.
std::vector<std::string> ocr_words(const fs::path& image) {
  const auto text = run_capture("tesseract '" + image.string() + "' - 2>/dev/null");
  std::vector<std::string> words;
  std::string word;
  for (char ch : text + " ") {
    if (std::isalnum(static_cast<unsigned char>(ch))) {
      word += ch;
    } else {
      if (word.size() >= 3) words.push_back(word);
      word.clear();
    }
  }
  return words;
}

TEST(StimulusRaster, RayCapsuleHitsMatchABruteForceMarchOfTheDistanceField) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3), r(0.01, 0.08);
  int hits = 0, misses = 0;
  for (int k = 0; k < 300; ++k) {
    video::Capsule c{Vector3d(u(rng), u(rng), u(rng)), Vector3d(u(rng), u(rng), u(rng)), r(rng)};
    if (k % 10 == 0) c.b = c.a;  // spheres too
    const Vector3d o(1.5, u(rng), u(rng));
    const Vector3d target = 0.5 * (c.a + c.b) + Vector3d(u(rng), u(rng), u(rng)) * 0.4;
    const Vector3d d = (target - o).normalized();
    const auto fast = video::ray_capsule(o, d, c);
    const auto slow = marched_hit(o, d, c);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << "ray " << k;
    if (fast) {
      EXPECT_NEAR(*fast, *slow, 1e-4) << "ray " << k;
      EXPECT_NEAR(segment_distance(o + *fast * d, c), 0.0, 1e-9);
      ++hits;
    } else {
      ++misses;
    }
  }
  EXPECT_GT(hits, 50);
  EXPECT_GT(misses, 50);
}

TEST(StimulusRaster, ASphereCoversItsAnalyticOutlineAndIsLitFromTheFront) {
  video::SceneCamera cam;
  cam.width = 320;
  cam.height = 240;
  cam.vfov_deg = 40;
  cam.position = Vector3d(2.0, 0, 0.2);
  cam.target = Vector3d(0, 0, 0.2);
  video::Backdrop backdrop;
  backdrop.floor_z = -5;  // nothing but the wall behind the sphere
  const video::CapsuleRaster raster(cam, backdrop);
  const cv::Mat empty = raster.render({});
  const double radius = 0.25;
  const video::Capsule sphere{cam.target, cam.target, radius, cv::Vec3f(0.8f, 0.8f, 0.8f), 0.0f};
  const cv::Mat img = raster.render({sphere});
  cv::Mat diff;
  cv::absdiff(img, empty, diff);
  cv::Mat gray;
  cv::cvtColor(diff, gray, cv::COLOR_BGR2GRAY);
  // On the axis a sphere's outline is a circle of angular radius asin(r / D).
  const double outline_px = raster.focal_px() * std::tan(std::asin(radius / 2.0));
  const double covered = cv::countNonZero(gray > 2);
  EXPECT_NEAR(covered, M_PI * outline_px * outline_px, 0.03 * M_PI * outline_px * outline_px);
  const auto centre = raster.project(cam.target);
  EXPECT_NEAR(centre.x(), 160, 1e-9);
  EXPECT_NEAR(centre.y(), 120, 1e-9);
  // The key light comes from the camera's upper left: that side of the sphere is the brighter.
  const auto at = [&](double dx, double dy) {
    const auto v = img.at<cv::Vec3b>(static_cast<int>(centre.y() + dy), static_cast<int>(centre.x() + dx));
    return (v[0] + v[1] + v[2]) / 3.0;
  };
  EXPECT_GT(at(-0.5 * outline_px, -0.5 * outline_px), at(0.5 * outline_px, 0.5 * outline_px) + 30);
}

TEST(StimulusBody, ArmCapsulesFollowTheForwardKinematicsAndTheHeadFollowsItsYaw) {
  const auto model = kin::nao_model_default();
  std::map<std::string, double> angles{{"HeadYaw", 0.6},      {"HeadPitch", 0.0},      {"LShoulderPitch", -0.8},
                                       {"LShoulderRoll", 0.3}, {"LElbowYaw", -0.4},     {"LElbowRoll", -1.0},
                                       {"RShoulderPitch", 0.5}, {"RShoulderRoll", -0.2}};
  const auto body = video::pose_nao_body(model, angles);
  for (auto side : kin::kArmSides) {
    auto q = video::nao_rest_arm(side);  // joints the map lacks rest
    const auto& names = kin::NaoModel::arm_joint_names(side);
    for (int i = 0; i < kin::kArmJointCount; ++i)
      if (angles.count(names[static_cast<std::size_t>(i)])) q[static_cast<std::size_t>(i)] = angles.at(names[static_cast<std::size_t>(i)]);
    const auto fk = kin::forward_kinematics(model, side, q);
    const auto& posed = body.arms[static_cast<std::size_t>(side)];
    EXPECT_LT((posed.wrist - fk.wrist).norm(), 1e-12);
    EXPECT_LT((posed.hand - fk.hand).norm(), 1e-12);
    // An upper-arm capsule runs from the shoulder to the elbow.
    const bool found = std::any_of(body.capsules.begin(), body.capsules.end(), [&](const video::Capsule& c) {
      return (c.a - fk.shoulder).norm() < 1e-12 && (c.b - fk.elbow).norm() < 1e-12;
    });
    EXPECT_TRUE(found);
  }
  EXPECT_LT((body.gaze - Vector3d(std::cos(0.6), std::sin(0.6), 0)).norm(), 1e-12);
  // BodyYaw turns the whole robot: the left hand moves by the same rotation.
  angles["BodyYaw"] = 0.5;
  const auto turned = video::pose_nao_body(model, angles);
  const Vector3d expected = Eigen::AngleAxisd(0.5, Vector3d::UnitZ()) * body.arms[0].hand;
  EXPECT_LT((turned.arms[0].hand - expected).norm(), 1e-12);
  // The feet stand on the floor.
  double lowest = 1;
  for (const auto& c : body.capsules) lowest = std::min({lowest, c.a.z() - c.radius, c.b.z() - c.radius});
  EXPECT_NEAR(lowest, video::kNaoFloorZ, 1e-9);
}

TEST(StimulusFrames, TheArmsMotionChangesPixelsWhereTheArmIsAndNowhereElse) {
  const auto dir = scratch_dir("stimulus-frames");
  store::Store store(dir);
  const auto s = write_synthetic_trial(store);  // the left shoulder pitch rises from 1.4 to 0.5 rad
  const auto tl = video::load_timeline(store, s.id);
  video::StimulusOptions o;
  o.width = 640;
  o.height = 360;
  const video::StimulusRenderer renderer(tl, kin::nao_model_default(), o);
  const cv::Mat a = renderer.render(0.0), b = renderer.render(1.125);
  ASSERT_EQ(a.size(), cv::Size(640, 360));
  cv::imwrite((dir / "t0.png").string(), a);
  cv::imwrite((dir / "t1.png").string(), b);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  const cv::Rect moved = cv::boundingRect(diff > 12);
  ASSERT_GT(moved.area(), 0) << "nothing moved";
  // Where the left hand is at 1.125 s lies inside the region that changed.
  const video::CapsuleRaster raster(video::stimulus_camera(o), video::Backdrop{});
  const auto hand = raster.project(video::pose_nao_body(kin::nao_model_default(), tl.angles_at(1.125)).arms[0].hand);
  EXPECT_TRUE(moved.contains(cv::Point(static_cast<int>(hand.x()), static_cast<int>(hand.y())))) << moved << " hand " << hand.transpose();
  // The legs stand still: the bottom fifth of the frame is the same in both.
  EXPECT_EQ(cv::countNonZero(diff(cv::Rect(0, 288, 640, 72)) > 12), 0);
  // The same time renders the same picture (no noise, nothing random).
  EXPECT_EQ(cv::norm(renderer.render(1.125), b, cv::NORM_INF), 0);
}

TEST(StimulusJobs, EachStyleIsItsOwnJobAndFileReportsProgressAndShowsNoScenarioCard) {
  if (!have_program("ffmpeg")) GTEST_SKIP() << "ffmpeg not installed";
  const auto dir = scratch_dir("stimulus-jobs");
  store::Store store(dir);
  const auto a = write_synthetic_trial(store, true, true, "trial-a", "dog_bark");
  video::VideoParams p;
  p.audio_rate = 16000;
  p.title_card_s = 1.0;
  p.encoder.threads = 1;
  p.stimulus.width = 320;
  p.stimulus.height = 240;
  p.stimulus.fps = 25;
  video::VideoJobs jobs(store, p);
  EXPECT_EQ(jobs.trial_status("trial-a", video::VideoStyle::stimulus)["status"], "none");
  jobs.request_trial("trial-a", 0, video::VideoStyle::stimulus);
  // The worker reports the share of frames written while it encodes, never going back.
  std::vector<double> seen;
  for (;;) {
    const auto s = jobs.trial_status("trial-a", video::VideoStyle::stimulus);
    if (s["status"] == "done" || s["status"] == "failed") break;
    if (s.contains("progress")) seen.push_back(s["progress"].get<double>());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto done = jobs.trial_status("trial-a", video::VideoStyle::stimulus);
  ASSERT_EQ(done["status"], "done") << done.dump();
  EXPECT_EQ(done["media"], "/api/trials/trial-a/media/stimulus.webm");
  EXPECT_EQ(done["width"], 320);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_TRUE(std::any_of(seen.begin(), seen.end(), [](double v) { return v > 0 && v < 1; })) << seen.size() << " samples";
  // The analysis video is another job and file; neither replaces the other.
  EXPECT_EQ(jobs.trial_status("trial-a")["status"], "none");
  jobs.request_trial("trial-a");
  jobs.wait_idle();
  EXPECT_EQ(jobs.trial_status("trial-a")["media"], "/api/trials/trial-a/media/video.webm");
  EXPECT_TRUE(store.media("trial-a", "stimulus.webm").has_value());
  // Stimulus survey videos: no card (and so nothing naming the scenario) unless titles are given.
  const int trial_frames = video::frame_count(a.duration_s, 25);
  const auto bare = jobs.request_survey({"trial-a"}, {}, video::VideoStyle::stimulus);
  const auto titled = jobs.request_survey({"trial-a"}, {"Video 1"}, video::VideoStyle::stimulus);
  jobs.wait_idle();
  EXPECT_EQ((*jobs.survey_status(bare["id"].get<std::string>()))["frames"], trial_frames);
  EXPECT_EQ((*jobs.survey_status(titled["id"].get<std::string>()))["frames"], trial_frames + video::frame_count(1.0, 25));
}

TEST(StimulusVideo, MakeVideoStimulusIsA1280x720H264AacFileOfTheTrialWithoutText) {
  if (!have_program("ffmpeg") || !have_program("ffprobe")) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  ASSERT_TRUE(have_program("tesseract")) << "tesseract (Debian tesseract-ocr) is installed by scripts/setup.sh";
  const auto dir = scratch_dir("stimulus-video");
  const auto out = dir / "stimulus.mp4";
  const std::string cmd = binary().string() + " make-video --scenario dog_bark --seed 3 --style stimulus --out '" + out.string() +
                          "' --data-dir '" + (dir / "data").string() + "' --json 2>/dev/null";
  auto printed = run_capture(cmd);
  while (!printed.empty() && printed.back() == '\n') printed.pop_back();
  const auto result = nlohmann::json::parse(printed.substr(printed.rfind('\n') == std::string::npos ? 0 : printed.rfind('\n') + 1));
  ASSERT_TRUE(result.contains("trial")) << printed;
  EXPECT_EQ(result["style"], "stimulus");
  EXPECT_EQ(result["width"], 1280);
  EXPECT_EQ(result["height"], 720);
  EXPECT_EQ(result["fps"], 30);
  EXPECT_GT(result["encode_s_per_video_s"].get<double>(), 0);
  // The stored trial: the stimulus video is its media, next to nothing else of this style.
  store::Store store(dir / "data");
  const auto id = result["trial"].get<std::string>();
  ASSERT_TRUE(store.media(id, "stimulus.mp4").has_value());
  const auto trial_s = video::load_timeline(store, id).duration_s;

  const auto streams = run_capture("ffprobe -v error -show_entries stream=codec_type,codec_name,width,height,r_frame_rate -show_entries "
                                   "format=duration -of json '" + out.string() + "'");
  const auto probe = nlohmann::json::parse(streams);
  bool h264 = false, aac = false;
  for (const auto& st : probe["streams"]) {
    if (st["codec_type"] == "video") {
      h264 = st["codec_name"] == "h264";
      EXPECT_EQ(st["width"], 1280);
      EXPECT_EQ(st["height"], 720);
      EXPECT_EQ(st["r_frame_rate"], "30/1");
    }
    if (st["codec_type"] == "audio") aac = st["codec_name"] == "aac";
  }
  EXPECT_TRUE(h264 && aac) << streams;
  EXPECT_NEAR(std::stod(probe["format"]["duration"].get<std::string>()), trial_s, 0.1);

  // Frames at the onset and one second later differ (the robot moved); a recogniser reads no
  // word in them, while it does read the analysis style's captions of the same trial.
  std::vector<cv::Mat> frames;
  for (const char* at : {"0.05", "1.0", "2.0"}) {
    const auto png = dir / (std::string("frame-") + at + ".png");
    ASSERT_EQ(std::system(("ffmpeg -v error -y -ss " + std::string(at) + " -i '" + out.string() + "' -frames:v 1 '" + png.string() + "'").c_str()), 0);
    frames.push_back(cv::imread(png.string()));
    EXPECT_TRUE(ocr_words(png).empty()) << "text read in the stimulus frame at " << at << " s";
  }
  cv::Mat diff;
  cv::absdiff(frames[0], frames[1], diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(diff > 20), 2000) << "the robot barely moved between 0 and 1 s";
  const auto analysis = dir / "analysis.webm";
  ASSERT_EQ(std::system((binary().string() + " make-video --trial " + id + " --data-dir '" + (dir / "data").string() + "' --out '" +
                         analysis.string() + "' > /dev/null 2>&1").c_str()), 0);
  const auto captioned = dir / "analysis.png";
  ASSERT_EQ(std::system(("ffmpeg -v error -y -ss 2.0 -i '" + analysis.string() + "' -frames:v 1 -vf scale=1280:-1 '" + captioned.string() + "'").c_str()), 0);
  EXPECT_FALSE(ocr_words(captioned).empty()) << "the recogniser reads nothing even in the captioned analysis frame";
}

}  // namespace
}  // namespace startle::test
