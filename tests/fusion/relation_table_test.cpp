#include "core/fusion/relation_table.hpp"

#include <gtest/gtest.h>

#include "tests/support/test_env.hpp"

using namespace startle::fusion;
using Strings = std::vector<std::string>;

namespace {
RelationTable shipped() { return RelationTable::load(startle::test::source_dir() / "config" / "relations.json"); }
}  // namespace

// The shipped table must be exactly the paper's Table 1 (TV relates to every sound).
TEST(RelationTable, ShippedTableIsExactlyTable1) {
  const auto t = shipped();
  EXPECT_EQ(t.objects(), (Strings{"dog", "door", "human", "television", "window"}));
  EXPECT_EQ(t.sound_classes().size(), 14u);
  EXPECT_EQ(t.sounds_for("dog"), (Strings{"glass_breaking", "dog_bark"}));
  EXPECT_EQ(t.sounds_for("window"),
            (Strings{"thunderstorm", "siren", "car_horn", "dog_bark", "female_scream", "male_scream"}));
  EXPECT_EQ(t.sounds_for("door"), (Strings{"door_wood_knock", "door_wood_creaks"}));
  EXPECT_EQ(t.sounds_for("human"), (Strings{"glass_breaking", "sneezing", "clapping", "coughing", "laughing",
                                            "female_scream", "male_scream"}));
  EXPECT_EQ(t.sounds_for("television"), t.sound_classes());
  // 2 + 6 + 2 + 7 + 14 valid pairs in all.
  std::size_t pairs = 0;
  for (const auto& o : t.objects())
    for (const auto& s : t.sound_classes()) pairs += t.related(o, s);
  EXPECT_EQ(pairs, 31u);
}

TEST(RelationTable, LooksUpBothWays) {
  const auto t = shipped();
  EXPECT_TRUE(t.related("dog", "dog_bark"));
  EXPECT_FALSE(t.related("dog", "siren"));
  EXPECT_FALSE(t.related("human", "dog_bark"));
  EXPECT_FALSE(t.related("giraffe", "dog_bark"));
  EXPECT_EQ(t.objects_for("glass_breaking"), (Strings{"dog", "human", "television"}));
  EXPECT_EQ(t.objects_for("crying_baby"), (Strings{"television"}));
  EXPECT_EQ(t.objects_for("female_scream"), (Strings{"human", "television", "window"}));
  EXPECT_THROW(t.sounds_for("giraffe"), FusionError);
}

TEST(RelationTable, RejectsBadDocuments) {
  using nlohmann::json;
  const json ok = {{"sound_classes", {"a", "b"}}, {"relations", {{"x", {"a"}}}}};
  EXPECT_NO_THROW(RelationTable::from_json(ok));
  EXPECT_THROW(RelationTable::from_json(json::array()), FusionError);
  EXPECT_THROW(RelationTable::from_json({{"relations", {{"x", {"a"}}}}}), FusionError);
  EXPECT_THROW(RelationTable::from_json({{"sound_classes", {"a", "a"}}, {"relations", {{"x", {"a"}}}}}), FusionError);
  EXPECT_THROW(RelationTable::from_json({{"sound_classes", {"a"}}, {"relations", {{"x", {"zzz"}}}}}), FusionError);
  EXPECT_THROW(RelationTable::from_json({{"sound_classes", {"a"}}, {"relations", {{"x", json::array()}}}}), FusionError);
  EXPECT_THROW(RelationTable::from_json({{"sound_classes", {"a"}}, {"relations", {{"x", {1}}}}}), FusionError);
  EXPECT_THROW(RelationTable::load("/nonexistent/relations.json"), FusionError);
}

TEST(RelationTable, StarMeansEverySound) {
  const auto t = RelationTable::from_json({{"sound_classes", {"a", "b", "c"}}, {"relations", {{"tv", {"*"}}}}});
  EXPECT_EQ(t.sounds_for("tv"), (Strings{"a", "b", "c"}));
  const auto round = RelationTable::from_json(t.to_json());
  EXPECT_EQ(round.sounds_for("tv"), (Strings{"a", "b", "c"}));
}
