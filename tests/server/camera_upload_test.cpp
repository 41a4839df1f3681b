// The dashboard's webcam upload over HTTP: POST /api/trials/{id}/camera with the recording and
// the span to keep answers 202, the worker stores camera.webm (served as video/webm), and a
// study video {"trial", "source": "camera"} plays it; without the token, for an unknown trial,
// a body that is no video, or a missing/bad span the server refuses before anything is queued.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "tests/server/server_fixture.hpp"
#include "tests/video/programs.hpp"
#include "tests/video/synthetic_trial.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
namespace http = boost::beast::http;

std::string webcam_bytes(const std::filesystem::path& dir) {
  const auto f = dir / "webcam.webm";
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -f lavfi -i testsrc=s=320x240:r=25:d=3 "
                          "-f lavfi -i sine=frequency=440:duration=3 -c:v libvpx -b:v 300k -c:a libopus -f webm pipe:1 > '" +
                          f.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CameraUpload, TheRecordingIsStoredServedAndPlayableInAStudy) {
  if (!have_program("ffmpeg") || !have_program("ffprobe")) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  ServerFixture f("camera-upload");
  auto& store = f.app->store();
  write_synthetic_trial(store, true, true, "t-1");
  const auto bytes = webcam_bytes(f.dir);
  auto post = [&](const std::string& target, const std::string& body, const std::string& type, bool auth = true) {
    return f.http->request(http::verb::post, target, body, type, auth ? HttpClient::auth(f.token()) : std::map<std::string, std::string>{});
  };

  // Refusals, none of which queues anything.
  EXPECT_EQ(post("/api/trials/t-1/camera?start_s=0.5&duration_s=2", bytes, "video/webm", false).status, 401);
  EXPECT_EQ(post("/api/trials/nope/camera?start_s=0.5&duration_s=2", bytes, "video/webm").status, 404);
  const auto not_video = post("/api/trials/t-1/camera?start_s=0.5&duration_s=2", "hello, not a video", "video/webm");
  EXPECT_EQ(not_video.status, 415) << not_video.body;
  EXPECT_NE(not_video.body.find("not a WebM or MP4"), std::string::npos) << not_video.body;
  EXPECT_EQ(post("/api/trials/t-1/camera?start_s=0.5&duration_s=2", bytes, "application/json").status, 415);
  const auto no_span = post("/api/trials/t-1/camera", bytes, "video/webm");
  EXPECT_EQ(no_span.status, 400);
  EXPECT_NE(no_span.body.find("start_s"), std::string::npos) << no_span.body;
  EXPECT_EQ(post("/api/trials/t-1/camera?start_s=abc&duration_s=2", bytes, "video/webm").status, 400);
  EXPECT_EQ(post("/api/trials/t-1/camera?start_s=0&duration_s=0", bytes, "video/webm").status, 400);
  EXPECT_EQ(post("/api/trials/t-1/camera?start_s=0&duration_s=2&x=1", bytes, "video/webm").status, 400);
  EXPECT_EQ(f.http->get("/api/trials/t-1/camera").json()["status"], "none");

  const auto accepted = post("/api/trials/t-1/camera?start_s=0.5&duration_s=2", bytes, "video/webm");
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  json status;
  for (int i = 0; i < 600; ++i) {
    status = f.http->get("/api/trials/t-1/camera").json();
    if (status["status"] == "done" || status["status"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(status["status"], "done") << status.dump();
  EXPECT_NEAR(status["duration_s"].get<double>(), 2.0, 0.08);
  const auto media = f.http->get("/api/trials/t-1/media/camera.webm");
  EXPECT_EQ(media.status, 200);
  EXPECT_EQ(media.header("content-type"), "video/webm");
  EXPECT_GT(media.body.size(), 1000u);
  EXPECT_NE(media.body, bytes) << "stored as cut, not as uploaded";
  // Nothing of the upload is left in the work folder.
  for (const auto& e : std::filesystem::directory_iterator(store.data_dir() / "media" / ".video-work"))
    EXPECT_EQ(e.path().filename().string().find("camera-upload-"), std::string::npos) << e.path();

  // In a study: the camera source plays camera.webm; a trial filmed by nobody is refused.
  write_synthetic_trial(store, true, true, "t-2");
  auto study = [&](const json& video) {
    return f.http->post_json("/api/studies", {{"title", "Camera"}, {"instrument", "startle_fear_module"},
                                              {"groups", {"expert"}}, {"videos", {video}}},
                             f.token());
  };
  const auto refused = study({{"title", "Filmed"}, {"trial", "t-2"}, {"source", "camera"}});
  EXPECT_EQ(refused.status, 422) << refused.body;
  EXPECT_NE(refused.body.find("camera"), std::string::npos) << refused.body;
  const auto url_source = study({{"title", "Filmed"}, {"url", "https://example.org/a.mp4"}, {"source", "camera"}});
  EXPECT_EQ(url_source.status, 422);
  EXPECT_NE(url_source.body.find("definition.videos[0].source"), std::string::npos) << url_source.body;
  EXPECT_EQ(study({{"title", "Filmed"}, {"trial", "t-1"}, {"source", "webcam"}}).status, 422);
  const auto made = study({{"title", "Filmed"}, {"trial", "t-1"}, {"source", "camera"}});
  ASSERT_EQ(made.status, 201) << made.body;
  const auto people = f.http->post_json("/api/studies/" + made.json()["id"].dump() + "/participants",
                                        {{"group", "expert"}}, f.token());
  ASSERT_EQ(people.status, 201) << people.body;
  const std::string token = people.json()["participants"][0]["token"];
  const auto page = f.http->get("/api/participant/" + token).json();
  const auto played = f.http->get(page["videos"][0]["url"].get<std::string>());
  EXPECT_EQ(played.status, 200);
  EXPECT_EQ(played.header("content-type"), "video/webm");
  EXPECT_EQ(played.body, media.body);

  // A survey video from the camera: refused for a trial without a recording (naming it).
  const auto survey = f.http->post_json("/api/survey-videos", {{"trials", {"t-1", "t-2"}}, {"source", "camera"}}, f.token());
  EXPECT_EQ(survey.status, 422) << survey.body;
  EXPECT_NE(survey.body.find("t-2"), std::string::npos) << survey.body;
  EXPECT_EQ(f.http->post_json("/api/survey-videos", {{"trials", {"t-1"}}, {"source", "phone"}}, f.token()).status, 400);
}

}  // namespace
}  // namespace startle::test
