// User scenarios are checked before anything is stored: the schema (422 naming the JSON path),
// sound classes the classifier has, objects the configured detector can report (its class map)
// and a verdict that is one of those objects or "not in view". GET /api/scenarios lists that
// vocabulary for the create form.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "core/fusion/relation_table.hpp"
#include "tests/server/server_fixture.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using verb = beast::http::verb;
namespace fs = std::filesystem;

json good_scenario() {
  return {{"description", "a dog barks on the left"},
          {"sound", {{"file", "/usr/share/sounds/dog.wav"}, {"class", "dog_bark"}, {"azimuth_deg", 40}}},
          {"scene", {{"objects", {{{"object", "dog"}, {"photo", "/usr/share/photos/dog.jpg"}, {"azimuth_deg", 40}}}}}},
          {"expected_verdict", "dog"}};
}

// The objects the shipped detector's class map reports, read from its sidecar here.
std::set<std::string> detector_objects() {
  const auto doc = json::parse(std::ifstream(source_dir() / "models/detector/nanodet_doorwin/nanodet_doorwin.json"));
  std::set<std::string> out;
  for (const auto& [k, v] : doc["class_map"].items()) out.insert(v.get<std::string>());
  return out;
}

void expect_refused(ServerFixture& f, const std::string& name, const json& scenario, const std::string& field) {
  auto r = f.http->put_json("/api/scenarios/" + name, scenario, f.token());
  EXPECT_EQ(r.status, 422) << field << ": " << r.body;
  ASSERT_TRUE(r.is_json_error()) << r.body;
  EXPECT_EQ(r.json()["detail"]["field"], field) << r.body;
  EXPECT_NE(r.json()["error"].get<std::string>().find(field), std::string::npos) << r.body;
}

TEST(ScenarioValidation, TheVocabularyIsTheClassifiersAndTheDetectors) {
  ServerFixture f("scenario-vocabulary");
  const auto v = f.http->get("/api/scenarios").json()["vocabulary"];
  const auto table = fusion::RelationTable::load(source_dir() / "config" / "relations.json");
  EXPECT_EQ(v["sound_classes"].get<std::vector<std::string>>(), table.sound_classes());
  const auto objects = v["objects"].get<std::vector<std::string>>();
  EXPECT_EQ(std::set<std::string>(objects.begin(), objects.end()), detector_objects());
  EXPECT_EQ(std::count(objects.begin(), objects.end(), "window"), 1) << "the shipped detector sees windows";
  EXPECT_EQ(std::count(objects.begin(), objects.end(), "door"), 1) << "the shipped detector sees doors";
  EXPECT_EQ(v["verdicts"].back(), "not in view");
}

TEST(ScenarioValidation, BadClassesObjectsAndVerdictsAre422NamingTheFieldAndNothingIsStored) {
  ServerFixture f("scenario-validation");
  const fs::path user_dir = f.dir / "data" / "scenarios";

  json s = good_scenario();
  s["sound"]["class"] = "banana_peel";
  expect_refused(f, "bad_class", s, "sound.class");
  s = good_scenario();
  s["scene"]["objects"][0]["object"] = "cat";  // the detector sees cats, but Table 1 has no cat
  expect_refused(f, "bad_object", s, "scene.objects[0].object");
  s = good_scenario();
  s["expected_verdict"] = "banana";
  expect_refused(f, "bad_verdict", s, "expected_verdict");
  s["expected_verdict"] = "Dog";  // exact names only
  expect_refused(f, "bad_verdict", s, "expected_verdict");
  // The schema, field by field.
  s = good_scenario();
  s["sound"].erase("class");
  expect_refused(f, "no_class", s, "sound.class");
  s = good_scenario();
  s["sound"]["azimuth_deg"] = 500;
  expect_refused(f, "far_away", s, "sound.azimuth_deg");
  s = good_scenario();
  s["colour"] = "blue";
  expect_refused(f, "unknown_key", s, "colour");
  s = good_scenario();
  s["name"] = "another_name";
  expect_refused(f, "named", s, "name");
  auto refused = f.http->put_json("/api/scenarios/bad_class", json::object({{"sound", {{"class", "banana_peel"}}}}), f.token());
  EXPECT_EQ(refused.status, 422);
  EXPECT_EQ(refused.json()["detail"]["field"], "sound.file");

  // An upload with a bad scenario stores neither the scenario nor its files.
  MultipartBuilder mp;
  json up = good_scenario();
  up["sound"]["file"] = "bang.wav";
  up["sound"]["class"] = "gunshot";
  mp.field("scenario", up.dump()).file("sound", "bang.wav", "audio/wav", "RIFF-bang");
  const auto [body, type] = mp.finish();
  auto r = f.http->request(verb::put, "/api/scenarios/uploaded", body, type, HttpClient::auth(f.token()));
  EXPECT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(r.json()["detail"]["field"], "sound.class");
  EXPECT_TRUE(r.json()["detail"]["allowed"].is_array());

  for (const char* name : {"bad_class", "bad_object", "bad_verdict", "no_class", "far_away", "unknown_key", "named", "uploaded"}) {
    EXPECT_EQ(f.http->get(std::string("/api/scenarios/") + name).status, 404) << name;
    EXPECT_FALSE(fs::exists(user_dir / name)) << name;
  }
  EXPECT_EQ(f.http->get("/api/scenarios").json()["scenarios"].size(), 2u);  // the two built-in ones

  // Valid ones are stored; a bad update leaves the stored one as it was.
  auto ok = f.http->put_json("/api/scenarios/good", good_scenario(), f.token());
  ASSERT_EQ(ok.status, 201) << ok.body;
  json unseen = good_scenario();
  unseen["expected_verdict"] = "not in view";
  unseen["scene"]["objects"][0]["object"] = "television";
  EXPECT_EQ(f.http->put_json("/api/scenarios/unseen", unseen, f.token()).status, 201);
  json worse = good_scenario();
  worse["expected_verdict"] = "banana";
  worse["description"] = "changed";
  expect_refused(f, "good", worse, "expected_verdict");
  EXPECT_EQ(f.http->get("/api/scenarios/good").json()["scenario"]["description"], "a dog barks on the left");
  EXPECT_EQ(f.http->request(verb::delete_, "/api/scenarios/good", "", "", HttpClient::auth(f.token())).status, 200);
  EXPECT_FALSE(fs::exists(user_dir / "good"));
}

}  // namespace
}  // namespace startle::test
