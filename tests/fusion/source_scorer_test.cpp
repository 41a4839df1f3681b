#include "core/fusion/source_scorer.hpp"

#include <gtest/gtest.h>

#include "core/fusion/sentence.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::fusion;

namespace {
SourceScorer scorer(double min_score = 0.05, double min_confidence = 0.0) {
  return SourceScorer(RelationTable::load(startle::test::source_dir() / "config" / "relations.json"),
                      ScorerParams{min_score, min_confidence});
}
const PairScore* find(const ScoreResult& r, const std::string& sound, const std::string& instance) {
  for (const auto& p : r.pairs)
    if (p.sound == sound && p.instance == instance) return &p;
  return nullptr;
}
}  // namespace

// Hand-computed: bark 0.7, glass 0.2, scream 0.1; dog (0.9 conf, d 0.1), human (0.8, d 0.5).
// dog/bark = 0.7*0.9*0.9 = 0.567, dog/glass = 0.2*0.9*0.9 = 0.162,
// human/glass = 0.2*0.8*0.5 = 0.08, human/scream = 0.1*0.8*0.5 = 0.04; human/bark is not in Table 1.
TEST(SourceScorer, Eq2OverEveryValidPair) {
  const auto r = scorer().score({{"dog_bark", 0.7}, {"glass_breaking", 0.2}, {"female_scream", 0.1}},
                                {{"dog", 0.9, 0.1}, {"human", 0.8, 0.5}});
  ASSERT_EQ(r.pairs.size(), 4u);
  EXPECT_NEAR(find(r, "dog_bark", "dog")->score, 0.567, 1e-12);
  EXPECT_NEAR(find(r, "glass_breaking", "dog")->score, 0.162, 1e-12);
  EXPECT_NEAR(find(r, "glass_breaking", "human")->score, 0.08, 1e-12);
  EXPECT_NEAR(find(r, "female_scream", "human")->score, 0.04, 1e-12);
  EXPECT_EQ(find(r, "dog_bark", "human"), nullptr);
  // Sorted best first, shares sum to one.
  EXPECT_EQ(r.pairs.front().sound, "dog_bark");
  double share = 0;
  for (std::size_t i = 0; i < r.pairs.size(); ++i) {
    share += r.pairs[i].share;
    if (i) {
      EXPECT_GE(r.pairs[i - 1].score, r.pairs[i].score);
    }
  }
  EXPECT_NEAR(share, 1.0, 1e-12);
  EXPECT_NEAR(find(r, "dog_bark", "dog")->share, 0.567 / 0.849, 1e-12);
  EXPECT_TRUE(r.verdict.in_view);
  EXPECT_EQ(r.verdict.label(), "dog");
  EXPECT_EQ(r.verdict.sound, "dog_bark");
  EXPECT_EQ(verdict_sentence(r.verdict), "I think it was the dog.");
}

// The distance term decides between two equally likely candidates: a scream with a person at
// d = 0.6 and a window at d = 0.1: human 0.9*0.95*0.4 = 0.342 < window 0.9*0.5*0.9 = 0.405.
TEST(SourceScorer, DistanceTermCanOverrideConfidence) {
  const auto r = scorer().score({{"female_scream", 0.9}}, {{"human", 0.95, 0.6}, {"window", 0.5, 0.1}});
  ASSERT_EQ(r.pairs.size(), 2u);
  EXPECT_NEAR(r.pairs[0].score, 0.405, 1e-12);
  EXPECT_NEAR(r.pairs[1].score, 0.342, 1e-12);
  EXPECT_EQ(r.verdict.label(), "window");
}

TEST(SourceScorer, TelevisionPairsWithEverySound) {
  const auto r = scorer().score({{"crying_baby", 0.5}, {"siren", 0.3}, {"door_wood_knock", 0.2}},
                                {{"television", 0.8, 0.0}});
  ASSERT_EQ(r.pairs.size(), 3u);
  EXPECT_NEAR(r.pairs[0].score, 0.4, 1e-12);
  EXPECT_EQ(r.pairs[0].sound, "crying_baby");
  EXPECT_EQ(verdict_sentence(r.verdict), "I think it was the TV.");
}

TEST(SourceScorer, SeveralInstancesOfAClassAreNumbered) {
  const auto r = scorer().score({{"laughing", 1.0}}, {{"human", 0.5, 0.5}, {"dog", 0.9, 0.0}, {"human", 0.5, 0.0}});
  ASSERT_EQ(r.pairs.size(), 2u);
  EXPECT_EQ(r.pairs[0].instance, "human_2");
  EXPECT_NEAR(r.pairs[0].score, 0.5, 1e-12);
  EXPECT_EQ(r.pairs[0].observation, 2);
  EXPECT_EQ(r.pairs[1].instance, "human_1");
  EXPECT_NEAR(r.pairs[1].score, 0.25, 1e-12);
}

// Beyond the paper: with nothing valid in view the verdict is "not in view", not a wrong object.
TEST(SourceScorer, NothingValidIsNotInView) {
  // A dog barking while only a person (not in Table 1 for barking) and an unmapped object are seen.
  const auto r = scorer().score({{"dog_bark", 0.95}}, {{"human", 0.9, 0.0}, {"", 0.9, 0.0}, {"giraffe", 0.9, 0.0}});
  EXPECT_TRUE(r.pairs.empty());
  EXPECT_FALSE(r.verdict.in_view);
  EXPECT_EQ(r.verdict.label(), "not in view");
  EXPECT_EQ(r.verdict.reason, "nothing valid in view");
  EXPECT_EQ(verdict_sentence(r.verdict), "I can't see what made that sound.");
  const auto empty = scorer().score({{"dog_bark", 0.95}}, {});
  EXPECT_EQ(empty.verdict.label(), "not in view");
}

TEST(SourceScorer, BestScoreBelowThresholdIsNotInView) {
  // 0.3 * 0.5 * (1 - 0.7) = 0.045 < 0.05; with a 0.04 threshold it is the dog.
  const std::vector<SoundHypothesis> s{{"dog_bark", 0.3}};
  const std::vector<ObjectObservation> o{{"dog", 0.5, 0.7}};
  const auto low = scorer(0.05).score(s, o);
  ASSERT_EQ(low.pairs.size(), 1u);
  EXPECT_NEAR(low.pairs[0].score, 0.045, 1e-12);
  EXPECT_EQ(low.verdict.label(), "not in view");
  EXPECT_EQ(low.verdict.reason, "best score below threshold");
  EXPECT_EQ(scorer(0.04).score(s, o).verdict.label(), "dog");
  // An object at distance 1 (the edge of what the capture covers) scores zero.
  EXPECT_EQ(scorer(0.0).score(s, {{"dog", 1.0, 1.0}}).verdict.label(), "not in view");
}

// The classifier's "unsure" threshold: a pair whose sound probability is below it is still scored
// (the pie chart shows it) but cannot be the verdict.
TEST(SourceScorer, UnsureSoundsCannotWin) {
  const auto unsure = [](double t) { return SourceScorer(RelationTable::load(startle::test::source_dir() / "config" / "relations.json"),
                                                         ScorerParams{0.05, 0.0, t}); };
  // Out-of-view bark heard with sneezing 0.19 while a person is in view: human/sneezing =
  // 0.19 * 0.9 * (1 - 0.1) = 0.1539 >= 0.05, so without the gate the person would be blamed.
  const std::vector<SoundHypothesis> s{{"dog_bark", 0.7}, {"sneezing", 0.19}};
  const std::vector<ObjectObservation> o{{"human", 0.9, 0.1}};
  EXPECT_EQ(unsure(0.0).score(s, o).verdict.label(), "human");
  const auto r = unsure(0.5).score(s, o);
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_NEAR(r.pairs[0].score, 0.1539, 1e-12);
  EXPECT_FALSE(r.pairs[0].sound_sure);
  EXPECT_EQ(r.verdict.label(), "not in view");
  // The bark itself is sure (0.7 >= 0.5): the dog is just not in view.
  EXPECT_EQ(r.verdict.reason, "nothing valid in view");
  EXPECT_EQ(verdict_sentence(r.verdict), "I can't see what made that sound.");
  // Every class below the threshold: the sound itself is unsure.
  const auto vague = unsure(0.5).score({{"dog_bark", 0.35}, {"sneezing", 0.3}}, o);
  EXPECT_EQ(vague.verdict.reason, "sound unsure");
  EXPECT_EQ(verdict_sentence(vague.verdict), "I'm not sure what that sound was, and I can't see what made it.");
  // A sure pair below an unsure one in score still wins: dog/bark 0.6*0.5*0.5 = 0.15 beats nothing,
  // while human/glass 0.4*0.9*1 = 0.36 is unsure at 0.5.
  const auto mixed = unsure(0.5).score({{"dog_bark", 0.6}, {"glass_breaking", 0.4}}, {{"human", 0.9, 0.0}, {"dog", 0.5, 0.5}});
  ASSERT_EQ(mixed.pairs.size(), 3u);
  EXPECT_EQ(mixed.pairs[0].object, "human");
  EXPECT_EQ(mixed.verdict.label(), "dog");
  EXPECT_EQ(mixed.verdict.sound, "dog_bark");
  EXPECT_NEAR(mixed.verdict.score, 0.15, 1e-12);
  EXPECT_THROW(unsure(1.5), FusionError);
}

// The most likely class may win from below the unsure threshold (down to the top-class floor);
// a side class with the same probability may not.
TEST(SourceScorer, TheTopClassIsSureAboveItsOwnFloor) {
  const auto table = RelationTable::load(startle::test::source_dir() / "config" / "relations.json");
  const auto gate = [&](double top_min) { return SourceScorer(table, ScorerParams{0.05, 0.0, 0.4, top_min}); };
  // A rendered male scream: male_scream 0.31 (top), crying_baby 0.19, dog_bark 0.17; a person in
  // view near the sound (distance 0.1, confidence 0.8) and no dog. human/male_scream =
  // 0.31 * 0.8 * 0.9 = 0.2232.
  const std::vector<SoundHypothesis> s{{"crying_baby", 0.19}, {"male_scream", 0.31}, {"dog_bark", 0.17}};
  const std::vector<ObjectObservation> o{{"human", 0.8, 0.1}};
  const auto r = gate(0.2).score(s, o);
  ASSERT_FALSE(r.pairs.empty());
  EXPECT_EQ(r.pairs[0].sound, "male_scream");
  EXPECT_TRUE(r.pairs[0].sound_sure);
  EXPECT_EQ(r.verdict.label(), "human");
  EXPECT_NEAR(r.verdict.score, 0.2232, 1e-12);
  // With the exception off (floor 1) or a floor above it, the absolute gate applies to it too.
  EXPECT_EQ(gate(1.0).score(s, o).verdict.reason, "sound unsure");
  EXPECT_EQ(gate(0.35).score(s, o).verdict.reason, "sound unsure");
  // A side class at 0.31 beside a top class at 0.5 is still unsure: glass (0.31) cannot blame the
  // person while the top class, dog_bark 0.5, has no dog in view.
  const auto side = gate(0.2).score({{"dog_bark", 0.5}, {"glass_breaking", 0.31}}, o);
  ASSERT_EQ(side.pairs.size(), 1u);
  EXPECT_FALSE(side.pairs[0].sound_sure);
  EXPECT_EQ(side.verdict.reason, "nothing valid in view");
  EXPECT_THROW(gate(1.5), FusionError);
}

TEST(SourceScorer, MinConfidenceDropsWeakDetections) {
  const auto r = scorer(0.0, 0.3).score({{"dog_bark", 1.0}}, {{"dog", 0.29, 0.0}, {"window", 0.31, 0.5}});
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_EQ(r.pairs[0].object, "window");
  EXPECT_EQ(r.pairs[0].instance, "window");
}

TEST(SourceScorer, BadInputIsClampedNotPropagated) {
  const auto r = scorer(0.0).score({{"dog_bark", 1.5}}, {{"dog", std::nan(""), -2.0}});
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_EQ(r.pairs[0].sound_probability, 1.0);
  EXPECT_EQ(r.pairs[0].confidence, 0.0);
  EXPECT_EQ(r.pairs[0].distance, 0.0);
  EXPECT_EQ(r.pairs[0].score, 0.0);
  EXPECT_THROW(SourceScorer(RelationTable{}, ScorerParams{2.0, 0.0}), FusionError);
}

TEST(PieSlices, SmallSharesBecomeOthers) {
  const auto r = scorer().score({{"dog_bark", 0.7}, {"glass_breaking", 0.2}, {"female_scream", 0.1}},
                                {{"dog", 0.9, 0.1}, {"human", 0.8, 0.5}});
  // shares: 0.668, 0.191, 0.094, 0.047 -> the last is "others" at 5 %.
  const auto slices = pie_slices(r.pairs, 0.05);
  ASSERT_EQ(slices.size(), 4u);
  EXPECT_EQ(slices[3]["label"], "others");
  EXPECT_NEAR(slices[3]["score"].get<double>(), 0.04, 1e-12);
  EXPECT_EQ(slices[3]["members"].size(), 1u);
  EXPECT_EQ(pie_slices(r.pairs, 0.0).size(), 4u);
  EXPECT_FALSE(pie_slices(r.pairs, 0.0).back().contains("members"));
}
