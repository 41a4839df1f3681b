// Study videos that name a stored trial or a survey video: the server checks them when the study
// is made (422 naming the field for an unknown id, a trial without a video, or a path that
// answers with JSON), lists each for the participant with their own link, and serves the file
// there with its video type, ETag and byte ranges — without the operator token.
#include <gtest/gtest.h>

#include <fstream>

#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {
using nlohmann::json;

struct StudyVideoSite {
  ServerFixture f{"study-videos"};
  std::string video_bytes = std::string("\x1a\x45\xdf\xa3", 4) + std::string(5000, 'v');  // WebM magic + payload
  StudyVideoSite() {
    auto& store = f.app->store();
    store.begin_trial("t-with-video", "", "dog_bark", 1.7e9, {});
    store.finish_trial("t-with-video", store::kDone, "", 1.7e9 + 5);
    store.add_media("t-with-video", "video.webm", "video", "video/webm", video_bytes);
    store.begin_trial("t-without", "", "dog_bark", 1.7e9, {});
    store.finish_trial("t-without", store::kDone, "", 1.7e9 + 5);
    std::filesystem::create_directories(store.data_dir() / "survey-videos");
    std::ofstream(store.data_dir() / "survey-videos" / "sv-1.webm", std::ios::binary) << "survey-bytes";
  }
  HttpResult create(const json& videos) const {
    return f.http->post_json("/api/studies",
                             {{"title", "Videos"}, {"instrument", "startle_fear_module"}, {"groups", {"expert"}},
                              {"videos", videos}},
                             f.token());
  }
};

TEST(StudyVideos, ATrialOrSurveyVideoIsServedThroughTheParticipantsLink) {
  StudyVideoSite site;
  const auto made = site.create({{{"title", "Reaction 1"}, {"trial", "t-with-video"}},
                                 {{"title", "Compilation"}, {"survey_video", "sv-1"}},
                                 {{"title", "Outside"}, {"url", "https://example.org/a.mp4"}}});
  ASSERT_EQ(made.status, 201) << made.body;
  const auto study_id = made.json()["id"];
  const auto people = site.f.http->post_json("/api/studies/" + study_id.dump() + "/participants", {{"group", "expert"}},
                                             site.f.token());
  ASSERT_EQ(people.status, 201) << people.body;
  const std::string token = people.json()["participants"][0]["token"];

  const auto page = site.f.http->get("/api/participant/" + token);  // no operator token
  ASSERT_EQ(page.status, 200) << page.body;
  const auto videos = page.json()["videos"];
  ASSERT_EQ(videos.size(), 3u);
  EXPECT_EQ(videos[0]["trial"], "t-with-video");
  EXPECT_EQ(videos[0]["position"], 0);
  EXPECT_EQ(videos[1]["survey_video"], "sv-1");
  EXPECT_EQ(videos[2]["url"], "https://example.org/a.mp4");  // outside: the browser loads it

  const std::string first = videos[0]["url"];
  EXPECT_EQ(first, "/api/participant/" + token + "/videos/0");
  const auto file = site.f.http->get(first);
  EXPECT_EQ(file.status, 200);
  EXPECT_EQ(file.header("content-type"), "video/webm");
  EXPECT_EQ(file.body, site.video_bytes);
  ASSERT_FALSE(file.header("etag").empty());
  EXPECT_EQ(site.f.http->get(first, {{"If-None-Match", file.header("etag")}}).status, 304);
  const auto part = site.f.http->get(first, {{"Range", "bytes=0-3"}});
  EXPECT_EQ(part.status, 206);
  EXPECT_EQ(part.body, site.video_bytes.substr(0, 4));

  const auto survey = site.f.http->get(videos[1]["url"].get<std::string>());
  EXPECT_EQ(survey.status, 200);
  EXPECT_EQ(survey.header("content-type"), "video/webm");
  EXPECT_EQ(survey.body, "survey-bytes");

  // Another participant's token, an index past the end, or a video deleted since: 404, JSON.
  EXPECT_EQ(site.f.http->get("/api/participant/nobody/videos/0").status, 404);
  EXPECT_EQ(site.f.http->get("/api/participant/" + token + "/videos/3").status, 404);
  EXPECT_EQ(site.f.http->get("/api/participant/" + token + "/videos/2").status, 404);  // outside URL
  EXPECT_EQ(site.f.http->get("/api/participant/" + token + "/videos/-1").status, 404);
  std::filesystem::remove(site.f.app->store().data_dir() / "survey-videos" / "sv-1.webm");
  const auto gone = site.f.http->get(videos[1]["url"].get<std::string>());
  EXPECT_EQ(gone.status, 404);
  EXPECT_TRUE(gone.is_json_error()) << gone.body;
  const auto again = site.f.http->get("/api/participant/" + token).json()["videos"][1];
  EXPECT_TRUE(again["url"].is_null()) << again;
  EXPECT_NE(again["error"].get<std::string>().find("sv-1"), std::string::npos);
}

TEST(StudyVideos, VideosThatPlayNothingAreRefusedNamingTheField) {
  StudyVideoSite site;
  auto refused = [&](const json& video, const std::string& field, const std::string& says) {
    const auto r = site.create({{{"title", "ok"}, {"trial", "t-with-video"}}, video});
    EXPECT_EQ(r.status, 422) << video << " " << r.body;
    if (r.status != 422) return;
    const auto j = r.json();
    EXPECT_EQ(j["detail"]["field"], field) << r.body;
    EXPECT_NE(j["error"].get<std::string>().find(says), std::string::npos) << r.body;
  };
  refused({{"title", "x"}, {"trial", "no-such"}}, "definition.videos[1].trial", "no trial 'no-such'");
  refused({{"title", "x"}, {"trial", "t-without"}}, "definition.videos[1].trial", "has no video yet");
  refused({{"title", "x"}, {"survey_video", "sv-9"}}, "definition.videos[1].survey_video", "no survey video 'sv-9'");
  // The trial's video *job* answers with JSON, not a video: the form's old suggestion.
  refused({{"title", "x"}, {"url", "/api/trials/t-with-video/video"}}, "definition.videos[1].url", "does not serve a video");
  refused({{"title", "x"}, {"url", "/api/trials/t-with-video/media/nope.webm"}}, "definition.videos[1].url",
          "no video named 'nope.webm'");
  // Two sources, or none, is a malformed definition.
  const auto two = site.create({{{"title", "x"}, {"trial", "t-with-video"}, {"url", "https://example.org/a.mp4"}}});
  EXPECT_EQ(two.status, 422);
  EXPECT_NE(two.body.find("exactly one of"), std::string::npos) << two.body;
  const auto bad_id = site.create({{{"title", "x"}, {"trial", "../startle.db"}}});
  EXPECT_EQ(bad_id.status, 422);
  EXPECT_NE(bad_id.body.find("must be a trial id"), std::string::npos) << bad_id.body;
  // A path that does serve the video is fine, and nothing was stored for the refused ones.
  const auto by_path = site.create({{{"title", "x"}, {"url", "/api/trials/t-with-video/media/video.webm"}}});
  EXPECT_EQ(by_path.status, 201) << by_path.body;
  EXPECT_EQ(site.f.http->get("/api/studies", HttpClient::auth(site.f.token())).json()["studies"].size(), 1u);
}

TEST(StudyVideos, ATrialWithAStimulusVideoPlaysThatOneAndWatchingUnlocksItsItems) {
  StudyVideoSite site;
  const std::string stimulus = std::string("\x1a\x45\xdf\xa3", 4) + std::string(3000, 's');
  site.f.app->store().add_media("t-with-video", "stimulus.webm", "video", "video/webm", stimulus);
  const auto made = site.f.http->post_json(
      "/api/studies",
      {{"title", "Videos"}, {"instrument", "startle_fear_module"}, {"groups", {"expert"}},
       {"videos", {{{"title", "Reaction 1"}, {"trial", "t-with-video"}}}},
       {"options", {{"ratings", "per_video"}, {"require_watched", true}}}},
      site.f.token());
  ASSERT_EQ(made.status, 201) << made.body;
  const auto people = site.f.http->post_json("/api/studies/" + made.json()["id"].dump() + "/participants", {{"group", "expert"}},
                                             site.f.token());
  const std::string token = people.json()["participants"][0]["token"];
  const std::string base = "/api/participant/" + token;
  // The survey sees the rendered robot, not the analysis view with its captions.
  EXPECT_EQ(site.f.http->get(base + "/videos/0").body, stimulus);

  ASSERT_EQ(site.f.http->post_json(base + "/consent", json::object()).status, 200);
  const auto early = site.f.http->post_json(base + "/answers", {{"item", "Q1"}, {"value", 3}, {"video", 0}});
  EXPECT_EQ(early.status, 422) << early.body;
  EXPECT_NE(early.json()["error"].get<std::string>().find("to the end"), std::string::npos);
  EXPECT_EQ(site.f.http->post_json(base + "/answers", {{"item", "Q1"}, {"value", 3}}).status, 422);  // no video named
  EXPECT_EQ(site.f.http->post_json(base + "/videos/1/watched", json::object()).status, 404);
  EXPECT_EQ(site.f.http->post_json(base + "/answers", {{"item", "Q1"}, {"value", 3}, {"video", "0"}}).status, 422);
  const auto watched = site.f.http->post_json(base + "/videos/0/watched", json::object());
  ASSERT_EQ(watched.status, 200) << watched.body;
  EXPECT_EQ(watched.json()["video"], 0);
  EXPECT_EQ(site.f.http->get(base).json()["videos"][0]["watched"], true);
  const auto saved = site.f.http->post_json(base + "/answers", {{"answers", {{{"item", "Q1"}, {"value", 3}}}}, {"video", 0}});
  ASSERT_EQ(saved.status, 201) << saved.body;
  EXPECT_EQ(saved.json()["saved"][0]["video"], 0);
  EXPECT_EQ(site.f.http->get(base).json()["video_answers"]["0"]["Q1"], 3);
}

}  // namespace
}  // namespace startle::test
