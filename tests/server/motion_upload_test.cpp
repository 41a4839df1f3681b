// POST /api/motion/demonstrations: a good upload is stored in the motion clip format (and
// listed, read back, deleted); malformed, absurd or implausible uploads get 4xx and store nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "models/motion/demo_synthesiser.hpp"
#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using verb = boost::beast::http::verb;

// A synthetic demonstration as the Record page sends it: poseWorldLandmarks 11..16 per frame.
json upload_of(const motion::MotionClip& clip, const std::string& fear_class = "cover_head") {
  json frames = json::array();
  for (const auto& f : clip.frames) {
    json row = json::array();
    for (const auto* p : {&f.l_shoulder, &f.r_shoulder, &f.l_elbow, &f.r_elbow, &f.l_wrist, &f.r_wrist})
      row.push_back({(*p)(0), (*p)(1), (*p)(2), 0.99});
    frames.push_back(std::move(row));
  }
  return {{"fear_class", fear_class}, {"subject", "p01"}, {"fps", clip.fps}, {"frames", frames}, {"source", "test.webm"}};
}

motion::MotionClip demo(double fps = 10) {
  return motion::synthesise_demo("cover_head", motion::default_bodies()[0], 7, fps);
}

TEST(MotionUpload, StoresListsReadsAndDeletesADemonstration) {
  ServerFixture f("motion-upload-ok");
  const auto clip = demo();
  json body = upload_of(clip);
  // A masked joint (low visibility) is interpolated between its neighbours in time.
  body["frames"][5][2][3] = 0.1;
  body["trim"] = {{"start", 1}, {"end", static_cast<int>(clip.frames.size()) - 1}};
  EXPECT_EQ(f.http->post_json("/api/motion/demonstrations", body).status, 401);
  auto r = f.http->post_json("/api/motion/demonstrations", body, f.token());
  ASSERT_EQ(r.status, 201) << r.body;
  const json stored = r.json();
  EXPECT_EQ(stored["fear_class"], "cover_head");
  EXPECT_EQ(stored["subject"], "p01");
  EXPECT_EQ(stored["frames"], clip.frames.size() - 2);
  EXPECT_NEAR(stored["body"]["shoulder_width_m"].get<double>(), 0.36, 0.02);
  const std::string id = stored["id"];

  auto list = f.http->get("/api/motion/demonstrations?fear_class=cover_head").json();
  ASSERT_EQ(list["count"], 1);
  EXPECT_EQ(list["demonstrations"][0]["id"], id);
  EXPECT_EQ(f.http->get("/api/motion/demonstrations?fear_class=cover_ears").json()["count"], 0);

  // The file is a motion clip the trainer reads.
  const auto file = f.dir / "data" / "motion" / "demonstrations" / (id + ".json");
  const auto back = motion::read_motion_clip(file);
  ASSERT_EQ(back.frames.size(), clip.frames.size() - 2);
  EXPECT_DOUBLE_EQ(back.fps, clip.fps);
  for (std::size_t i = 0; i < back.frames.size(); ++i) {
    const auto& want = clip.frames[i + 1];  // trimmed by one frame at the start
    if (i + 1 == 5) {
      const Eigen::Vector3d mid = 0.5 * (clip.frames[4].l_elbow + clip.frames[6].l_elbow);
      EXPECT_LT((back.frames[i].l_elbow - mid).norm(), 2e-4);
    } else {
      EXPECT_LT((back.frames[i].l_elbow - want.l_elbow).norm(), 2e-4) << i;
    }
    EXPECT_LT((back.frames[i].r_wrist - want.r_wrist).norm(), 2e-4) << i;
    EXPECT_LT((back.frames[i].l_shoulder - want.l_shoulder).norm(), 2e-4) << i;
  }

  auto one = f.http->get("/api/motion/demonstrations/" + id);
  ASSERT_EQ(one.status, 200);
  EXPECT_EQ(one.json()["frames"].size(), back.frames.size());
  EXPECT_EQ(one.json()["frames"][0].size(), 18u);
  EXPECT_EQ(f.http->get("/api/motion/demonstrations/nope").status, 404);
  EXPECT_EQ(f.http->get("/api/motion/demonstrations/..%2Fconfig").status, 404);

  EXPECT_EQ(f.http->request(verb::delete_, "/api/motion/demonstrations/" + id).status, 401);
  EXPECT_EQ(f.http->request(verb::delete_, "/api/motion/demonstrations/" + id, "", "", HttpClient::auth(f.token())).status, 200);
  EXPECT_EQ(f.http->request(verb::delete_, "/api/motion/demonstrations/" + id, "", "", HttpClient::auth(f.token())).status, 404);
  EXPECT_EQ(f.http->get("/api/motion/demonstrations").json()["count"], 0);
}

TEST(MotionUpload, MalformedAndAbsurdUploadsAreRejectedWith4xx) {
  ServerFixture f("motion-upload-bad");
  const json good = upload_of(demo());
  const auto n = good["frames"].size();
  auto with = [&](const std::string& key, const json& value) {
    json b = good;
    b[key] = value;
    return b;
  };
  auto frame_with = [&](std::size_t i, const json& frame) {
    json b = good;
    b["frames"][i] = frame;
    return b;
  };
  auto landmark_with = [&](std::size_t i, std::size_t k, const json& lm) {
    json b = good;
    b["frames"][i][k] = lm;
    return b;
  };
  json without_fps = good;
  without_fps.erase("fps");
  json all_zero = good;
  for (auto& fr : all_zero["frames"])
    for (auto& lm : fr) lm = {0, 0, 0, 1};
  json long_arms = good;  // wrists 1.5 m from the elbows: not a human arm
  for (auto& fr : long_arms["frames"]) {
    fr[4][0] = fr[2][0].get<double>() + 1.5;
    fr[5][0] = fr[3][0].get<double>() - 1.5;
  }
  json hidden_wrist = good;  // the left wrist (id 15) occluded in every frame
  for (auto& fr : hidden_wrist["frames"]) fr[4][3] = 0.05;
  json many = good;
  many["frames"] = json::array();
  for (int i = 0; i < 7201; ++i) many["frames"].push_back(good["frames"][i % n]);

  const std::vector<std::pair<std::string, json>> cases = {
      {"missing fps", without_fps},
      {"unknown field", with("colour", "red")},
      {"fps as text", with("fps", "thirty")},
      {"fps zero", with("fps", 0)},
      {"fps negative", with("fps", -30)},
      {"fps absurd", with("fps", 1e9)},
      {"unknown class", with("fear_class", "dance")},
      {"class not a string", with("fear_class", 3)},
      {"subject with a path", with("subject", "../etc")},
      {"empty subject", with("subject", "")},
      {"frames not an array", with("frames", "lots")},
      {"no frames", with("frames", json::array())},
      {"one frame", with("frames", json::array({good["frames"][0]}))},
      {"too many frames", many},
      {"frame of 5 landmarks", frame_with(3, json::array({{0, 0, 0, 1}, {0, 0, 0, 1}, {0, 0, 0, 1}, {0, 0, 0, 1}, {0, 0, 0, 1}}))},
      {"frame is a number", frame_with(3, 42)},
      {"landmark of 3 numbers", landmark_with(3, 1, {0.1, 0.2, 0.3})},
      {"landmark with text", landmark_with(3, 1, {0.1, "x", 0.3, 1})},
      {"non-finite (NaN is sent as null)", landmark_with(3, 1, {0.1, std::nan(""), 0.3, 1})},
      {"coordinate absurd", landmark_with(3, 1, {1e300, 0.2, 0.3, 1})},
      {"coordinate far away", landmark_with(3, 1, {0.1, 0.2, 30.0, 1})},
      {"visibility above 1", landmark_with(3, 1, {0.1, 0.2, 0.3, 1.5})},
      {"visibility negative", landmark_with(3, 1, {0.1, 0.2, 0.3, -0.5})},
      {"a joint never visible", hidden_wrist},
      {"min_visibility above 1", with("min_visibility", 1.5)},
      {"nobody in any frame", with("frames", json::array({nullptr, nullptr, nullptr, nullptr}))},
      {"all landmarks at the origin", all_zero},
      {"arms 1.5 m long", long_arms},
      {"landmark ids of another joint set", with("landmark_ids", {23, 24, 25, 26, 27, 28})},
      {"trim backwards", with("trim", {{"start", 10}, {"end", 5}})},
      {"trim beyond the end", with("trim", {{"start", 0}, {"end", n + 5}})},
      {"trim negative", with("trim", {{"start", -1}})},
      {"trim fractional", with("trim", {{"start", 1.5}})},
      {"trim unknown key", with("trim", {{"from", 1}})},
      {"too short after trimming", with("trim", {{"start", 0}, {"end", 3}})},
      {"body is an array", json::array({good})},
  };
  for (const auto& [name, body] : cases) {
    auto r = f.http->post_json("/api/motion/demonstrations", body, f.token());
    EXPECT_GE(r.status, 400) << name << ": " << r.body;
    EXPECT_LT(r.status, 500) << name << ": " << r.body;
    EXPECT_TRUE(r.is_json_error()) << name << ": " << r.body;
  }
  const auto A = HttpClient::auth(f.token());
  EXPECT_EQ(f.http->request(verb::post, "/api/motion/demonstrations", "{\"fps\": 3", "application/json", A).status, 400);
  EXPECT_EQ(f.http->request(verb::post, "/api/motion/demonstrations", good.dump(), "text/plain", A).status, 415);
  // Larger than recorder.max_upload_bytes (16 MiB) but within the server's body limit.
  std::string huge = good.dump();
  huge.insert(1, std::size_t(17) << 20, ' ');
  EXPECT_EQ(f.http->request(verb::post, "/api/motion/demonstrations", huge, "application/json", A).status, 413);
  EXPECT_EQ(f.http->get("/api/motion/demonstrations").json()["count"], 0);
  EXPECT_FALSE(std::filesystem::exists(f.dir / "data" / "motion" / "demonstrations") &&
               !std::filesystem::is_empty(f.dir / "data" / "motion" / "demonstrations"));
  // The good one still goes in, and so does the occluded wrist when the reviewer chooses to keep
  // MediaPipe's estimates of occluded joints.
  EXPECT_EQ(f.http->post_json("/api/motion/demonstrations", good, f.token()).status, 201);
  hidden_wrist["min_visibility"] = 0.0;
  EXPECT_EQ(f.http->post_json("/api/motion/demonstrations", hidden_wrist, f.token()).status, 201);
}

TEST(MotionRetrainRoute, RejectsBadRequests) {
  ServerFixture f("motion-retrain-bad");
  EXPECT_EQ(f.http->post_json("/api/motion/retrain", {{"fear_class", "cover_head"}}).status, 401);
  EXPECT_EQ(f.http->post_json("/api/motion/retrain", {{"fear_class", "dance"}}, f.token()).status, 422);
  EXPECT_EQ(f.http->post_json("/api/motion/retrain", json::object(), f.token()).status, 400);
  EXPECT_EQ(f.http->post_json("/api/motion/retrain", {{"fear_class", "cover_head"}, {"epochs", 0}}, f.token()).status, 400);
  EXPECT_EQ(f.http->post_json("/api/motion/retrain", {{"fear_class", "cover_head"}, {"speed", 2}}, f.token()).status, 400);
  // Without synthetic demonstrations and with nothing recorded there is nothing to learn from.
  EXPECT_EQ(f.http->post_json("/api/motion/retrain", {{"fear_class", "cover_head"}, {"synthetic_demos", 0}}, f.token()).status,
            422);
  EXPECT_EQ(f.http->get("/api/motion/retrain/none").status, 404);
  EXPECT_EQ(f.http->get("/api/motion/retrain").json()["jobs"].size(), 0u);
}

}  // namespace
}  // namespace startle::test
