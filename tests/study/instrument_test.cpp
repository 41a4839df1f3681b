// The shipped instruments load and say what the paper and Godspeed say; malformed instrument
// and study documents are rejected with the offending key named.
#include <gtest/gtest.h>

#include "core/study/instrument.hpp"
#include "core/study/study_model.hpp"
#include "tests/support/test_env.hpp"

namespace st = startle::study;
using nlohmann::json;

namespace {

std::string error_of(const json& doc) {
  try {
    st::parse_instrument(doc, "test");
  } catch (const st::InstrumentError& e) {
    return e.what();
  }
  return "no error";
}

json minimal() {
  return json::parse(R"({"id": "x", "version": "1", "title": "T", "scale": {"min": 1, "max": 5},
                         "subscales": [{"id": "s", "name": "S"}],
                         "items": [{"id": "a", "text": "A?", "subscale": "s"}, {"id": "b", "text": "B?", "subscale": "s", "reverse": true}]})");
}

}  // namespace

TEST(Instrument, ShippedLibraryHasThePaperItemsAndGodspeed) {
  const auto library = st::load_instrument_library(startle::test::source_dir() / "config/instruments");
  ASSERT_TRUE(library.count("startle_fear_module"));
  ASSERT_TRUE(library.count("godspeed"));

  const auto& paper = library.at("startle_fear_module");
  ASSERT_EQ(paper.items.size(), 10u);
  EXPECT_EQ(paper.items[0].id, "Q1");
  EXPECT_EQ(paper.items[9].id, "Q10");
  EXPECT_EQ(paper.scale.min, 1);
  EXPECT_EQ(paper.scale.max, 5);
  EXPECT_EQ(paper.scale.anchors.at(1), "very low / totally disagree");
  EXPECT_EQ(paper.scale.anchors.at(5), "very much / totally agree");
  EXPECT_EQ(paper.find_item("Q8")->text, "I can imagine that Nao is a living being.");
  EXPECT_EQ(paper.find_item("Q3")->text, "How successful do you think the robot's strategy was in finding the source of the sound?");
  EXPECT_EQ(paper.subscale_items("social_presence").size(), 3u);
  EXPECT_TRUE(paper.find_item("Q9")->reverse);

  const auto& godspeed = library.at("godspeed");
  EXPECT_EQ(godspeed.items.size(), 24u);
  ASSERT_EQ(godspeed.subscales.size(), 5u);
  const std::vector<std::pair<std::string, std::size_t>> sizes{
      {"anthropomorphism", 5}, {"animacy", 6}, {"likeability", 5}, {"perceived_intelligence", 5}, {"perceived_safety", 3}};
  for (const auto& [id, n] : sizes) EXPECT_EQ(godspeed.subscale_items(id).size(), n) << id;
  const auto* first = godspeed.find_item("anthropomorphism_1");
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(godspeed.anchors_for(*first).at(1), "Fake");
  EXPECT_EQ(godspeed.anchors_for(*first).at(5), "Natural");
}

TEST(Instrument, RoundTripsThroughJson) {
  const auto a = st::parse_instrument(minimal());
  const auto b = st::parse_instrument(st::instrument_to_json(a));
  EXPECT_EQ(st::instrument_to_json(a), st::instrument_to_json(b));
  EXPECT_EQ(b.items[1].reverse, true);
  EXPECT_EQ(b.subscale_items("s")[1].reverse, true);
}

TEST(Instrument, RejectsMalformedDocuments) {
  auto with = [](auto change) {
    auto d = minimal();
    change(d);
    return error_of(d);
  };
  EXPECT_NE(with([](json& d) { d["colour"] = "red"; }).find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["items"][1]["id"] = "a"; }).find("duplicate item id"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["items"][0]["subscale"] = "zz"; }).find("unknown subscale"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["scale"]["max"] = 1; }).find("min must be below max"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["scale"]["anchors"] = {{"7", "x"}}; }).find("outside the scale"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["scale"]["anchors"] = {{"one", "x"}}; }).find("not an integer"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["items"] = json::array(); }).find("non-empty array"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["items"][0]["reverse"] = "yes"; }).find("true or false"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["id"] = "has space"; }).find("instrument.id"), std::string::npos);
  EXPECT_NE(with([](json& d) { d.erase("version"); }).find("missing 'version'"), std::string::npos);
  EXPECT_NE(with([](json& d) { d["subscales"].push_back({{"id", "empty"}}); }).find("has no items"), std::string::npos);
  EXPECT_NE(error_of(json::array()).find("must be an object"), std::string::npos);
  EXPECT_THROW(st::load_instrument("/nonexistent.json"), st::InstrumentError);
}

TEST(Instrument, ValidatesAnswers) {
  const auto ins = st::parse_instrument(minimal());
  EXPECT_NO_THROW(st::validate_answer(ins, "a", 1));
  EXPECT_NO_THROW(st::validate_answer(ins, "a", 5));
  EXPECT_THROW(st::validate_answer(ins, "a", 0), st::InstrumentError);
  EXPECT_THROW(st::validate_answer(ins, "a", 6), st::InstrumentError);
  EXPECT_THROW(st::validate_answer(ins, "a", 2.5), st::InstrumentError);
  EXPECT_THROW(st::validate_answer(ins, "a", NAN), st::InstrumentError);
  EXPECT_THROW(st::validate_answer(ins, "nope", 3), st::InstrumentError);
}

TEST(StudyDefinition, ParsesAndValidates) {
  const auto ins = st::parse_instrument(minimal());
  auto doc = json::parse(R"({"title": "Pilot", "instrument": "x", "groups": ["expert", "non-expert"],
                             "videos": [{"title": "Trial 1", "url": "/api/trials/1/video"}],
                             "options": {"required": ["a"], "randomize_item_order": true, "comment": false}})");
  const auto d = st::parse_study_definition(doc, ins);
  EXPECT_EQ(d.groups.size(), 2u);
  EXPECT_TRUE(d.item_required("a"));
  EXPECT_FALSE(d.item_required("b"));
  EXPECT_TRUE(d.options.randomize_item_order);
  EXPECT_FALSE(d.options.comment);
  const auto again = st::parse_study_definition(st::study_definition_to_json(d), ins);
  EXPECT_EQ(st::study_definition_to_json(again), st::study_definition_to_json(d));

  auto bad = [&](auto change) {
    auto copy = doc;
    change(copy);
    try {
      st::parse_study_definition(copy, ins);
    } catch (const st::InstrumentError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(bad([](json& d) { d["groups"] = json::array(); }).find("groups"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d["groups"] = {"a", "a"}; }).find("duplicate group"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d["videos"][0]["url"] = "javascript:alert(1)"; }).find("url"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d["videos"][0]["url"] = "//evil.example/x"; }).find("url"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d["options"]["required"] = {"zz"}; }).find("not an item"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d["options"]["extra"] = 1; }).find("unknown key"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d["instrument"] = "other"; }).find("names 'other'"), std::string::npos);
  EXPECT_NE(bad([](json& d) { d.erase("title"); }).find("missing 'title'"), std::string::npos);
}
