// A study's videos in the store: per-participant video order, per-video ratings, `watched`
// unlocking the items, results split by video, exports that carry the video and its position,
// and a database made before any of this (schema 1) opening with the definition's order.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <set>

#include "core/study/csv_table.hpp"
#include "core/study/group_comparison.hpp"
#include "core/study/study_export.hpp"
#include "core/study/study_results.hpp"
#include "core/study/study_store.hpp"
#include "tests/support/test_env.hpp"

namespace st = startle::study;
using nlohmann::json;

namespace {

st::Instrument instrument() {
  return st::parse_instrument(json::parse(R"({"id": "pilot", "version": "1", "title": "Pilot",
      "scale": {"min": 1, "max": 5},
      "items": [{"id": "Q1", "text": "One?"}, {"id": "Q2", "text": "Two?"}]})"));
}

json study_document(const std::string& ratings, bool randomize_videos, bool require_watched) {
  return {{"title", "Videos"},
          {"instrument", "pilot"},
          {"groups", {"expert", "non-expert"}},
          {"videos",
           {{{"title", "A"}, {"url", "https://example.org/a.mp4"}},
            {{"title", "B"}, {"url", "https://example.org/b.mp4"}},
            {{"title", "C"}, {"url", "https://example.org/c.mp4"}}}},
          {"options", {{"ratings", ratings}, {"randomize_video_order", randomize_videos}, {"require_watched", require_watched}}}};
}

std::string refusal(auto&& f) {
  try {
    f();
  } catch (const st::StudyError& e) {
    return e.what();
  }
  return "";
}

std::size_t column(const st::CsvTable& t, const std::string& name) {
  const auto c = t.column(name);
  if (!c) throw std::runtime_error("no column " + name);
  return *c;
}

}  // namespace

TEST(StudyVideos, OptionsParseRoundTripAndRefuseNonsense) {
  const auto ins = instrument();
  const auto d = st::parse_study_definition(study_document("per_video", true, true), ins);
  EXPECT_EQ(d.options.ratings, st::RatingMode::per_video);
  EXPECT_TRUE(d.options.randomize_video_order);
  EXPECT_TRUE(d.options.require_watched);
  const auto again = st::parse_study_definition(st::study_definition_to_json(d), ins);
  EXPECT_EQ(again.options.ratings, st::RatingMode::per_video);
  EXPECT_TRUE(again.options.randomize_video_order && again.options.require_watched);
  EXPECT_EQ(st::study_video_id(d.videos[1]), "https://example.org/b.mp4");
  EXPECT_EQ(st::study_video_id({"t", "", "20261218-1", ""}), "trial:20261218-1");

  auto bad = study_document("twice", false, false);
  EXPECT_THROW(st::parse_study_definition(bad, ins), st::InstrumentError);
  bad = study_document("per_video", false, false);
  bad.erase("videos");
  EXPECT_THROW(st::parse_study_definition(bad, ins), st::InstrumentError);  // per-video ratings of no video
  bad = study_document("once", false, false);
  bad["options"]["require_watched"] = "yes";
  EXPECT_THROW(st::parse_study_definition(bad, ins), st::InstrumentError);
}

TEST(StudyVideos, RandomisedVideoOrderIsAStoredPermutationPerParticipant) {
  st::StudyStore store(":memory:");
  const auto ins = instrument();
  const auto id = store.create_study(st::parse_study_definition(study_document("once", true, false), ins), ins);
  std::set<std::vector<std::size_t>> orders;
  for (int i = 0; i < 30; ++i) {
    const auto p = store.add_participant(id, "expert");
    auto sorted = p.video_order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::vector<std::size_t>{0, 1, 2}));
    EXPECT_EQ(store.participant_by_token(p.token)->video_order, p.video_order);  // stored, not redrawn
    orders.insert(p.video_order);
  }
  EXPECT_GT(orders.size(), 1u);  // 30 draws from 6 orders are not all the same
  // Without randomisation everyone sees the definition's order.
  const auto fixed = store.create_study(st::parse_study_definition(study_document("once", false, false), ins), ins);
  EXPECT_EQ(store.add_participant(fixed, "expert").video_order, (std::vector<std::size_t>{0, 1, 2}));
}

TEST(StudyVideos, PerVideoRatingsUnlockWhenWatchedAndSplitResultsByVideo) {
  st::StudyStore store(":memory:");
  const auto ins = instrument();
  const auto id = store.create_study(st::parse_study_definition(study_document("per_video", true, true), ins), ins);
  const auto p = store.add_participant(id, "expert");
  store.record_consent(p.token);

  EXPECT_NE(refusal([&] { store.append_answer(p.token, "Q1", 4); }).find("needs its video"), std::string::npos);
  EXPECT_NE(refusal([&] { store.append_answer(p.token, "Q1", 4, 7); }).find("no video 7"), std::string::npos);
  EXPECT_NE(refusal([&] { store.append_answer(p.token, "Q1", 4, 1); }).find("watch video 2 (\"B\") to the end"), std::string::npos);
  EXPECT_NE(refusal([&] { store.record_watched(p.token, 3); }), "");

  const auto first = store.record_watched(p.token, 1);
  EXPECT_EQ(store.record_watched(p.token, 1), first);  // idempotent: the first time counts
  EXPECT_EQ(store.watched(p.id).size(), 1u);
  // A batch with one answer about an unwatched video stores none of it.
  EXPECT_NE(refusal([&] { store.append_answers(p.token, {{"Q1", 4, 1}, {"Q1", 2, 0}}); }), "");
  EXPECT_TRUE(store.answers_of(p.id).empty());

  store.append_answers(p.token, {{"Q1", 4, 1}, {"Q2", 2, 1}});
  store.record_watched(p.token, 0);
  store.append_answers(p.token, {{"Q1", 2, 0}, {"Q2", 5, 0}, {"Q1", 3, 0}});  // Q1 of video 0 changed: 3 counts
  // Video 2 neither watched nor rated: submit names both problems in turn.
  EXPECT_NE(refusal([&] { store.record_completion(p.token); }).find("not watched to the end: video 3 (\"C\")"), std::string::npos);
  store.record_watched(p.token, 2);
  const auto missing = refusal([&] { store.record_completion(p.token); });
  EXPECT_NE(missing.find("Q1 for video 3 (\"C\")"), std::string::npos) << missing;
  EXPECT_NE(missing.find("Q2 for video 3 (\"C\")"), std::string::npos) << missing;
  store.append_answers(p.token, {{"Q1", 1, 2}, {"Q2", 1, 2}});
  store.record_completion(p.token);

  const auto current = store.current_answers(p.id);
  EXPECT_EQ(current.size(), 6u);  // two items x three videos
  // One video: its own answers; all videos: the participant's mean over them.
  const auto video0 = st::study_results(store, id, true, 0);
  EXPECT_EQ(video0.items.values[0][0], 3.0);
  EXPECT_EQ(video0.items.values[0][1], 5.0);
  const auto all = st::study_results(store, id, true);
  EXPECT_DOUBLE_EQ(*all.items.values[0][0], (3.0 + 4.0 + 1.0) / 3);
  EXPECT_DOUBLE_EQ(*all.items.values[0][1], (5.0 + 2.0 + 1.0) / 3);
  EXPECT_NE(refusal([&] { st::study_results(store, id, true, 3); }), "");

  // Long export: every row names its video, the video's position in this participant's order
  // and when it was watched; the superseded Q1 of video 0 is not current.
  const auto long_csv = st::parse_csv(st::export_long_csv(store, id));
  ASSERT_EQ(long_csv.rows.size(), 7u);
  const auto order = store.participant_by_token(p.token)->video_order;
  const auto watched = store.watched(p.id);
  for (const auto& row : long_csv.rows) {
    const auto video = std::stoul(row[column(long_csv, "video_index")]);
    const auto position = std::find(order.begin(), order.end(), video) - order.begin() + 1;
    EXPECT_EQ(row[column(long_csv, "video_position")], std::to_string(position));
    EXPECT_EQ(row[column(long_csv, "video_id")], "https://example.org/" + std::string(1, char('a' + video)) + ".mp4");
    EXPECT_EQ(row[column(long_csv, "video_watched_at")], watched.at(video));
  }
  std::size_t superseded = 0;
  for (const auto& row : long_csv.rows) superseded += row[column(long_csv, "current")] == "0" ? 1 : 0;
  EXPECT_EQ(superseded, 1u);

  // Wide export of one video: its id, position and watched flag, and `startle analyze` reads
  // only the items from it.
  const auto wide = st::parse_csv(st::export_wide_csv(video0));
  EXPECT_EQ(wide.header, (std::vector<std::string>{"participant", "group", "video_id", "video_position", "watched", "Q1", "Q2"}));
  ASSERT_EQ(wide.rows.size(), 1u);
  EXPECT_EQ(wide.rows[0][3], std::to_string(std::find(order.begin(), order.end(), 0u) - order.begin() + 1));
  EXPECT_EQ(wide.rows[0][4], "1");
  EXPECT_EQ(st::grouped_data_from_csv(wide, "group").items, (std::vector<std::string>{"Q1", "Q2"}));
}

TEST(StudyVideos, RatedOnceTheItemsUnlockWhenEveryVideoIsWatched) {
  st::StudyStore store(":memory:");
  const auto ins = instrument();
  const auto id = store.create_study(st::parse_study_definition(study_document("once", false, true), ins), ins);
  const auto p = store.add_participant(id, "non-expert");
  store.record_consent(p.token);
  store.record_watched(p.token, 0);
  store.record_watched(p.token, 2);
  EXPECT_NE(refusal([&] { store.append_answer(p.token, "Q1", 4); }).find("watch every video"), std::string::npos);
  EXPECT_NE(refusal([&] { store.append_answer(p.token, "Q1", 4, 0); }).find("answers name no video"), std::string::npos);
  store.record_watched(p.token, 1);
  store.append_answer(p.token, "Q1", 4);
  store.append_answer(p.token, "Q2", 3);
  store.record_completion(p.token);
  EXPECT_NE(refusal([&] { st::study_results(store, id, true, 0); }).find("rates once"), std::string::npos);
  EXPECT_EQ(st::study_results(store, id).items.values[0][0], 4.0);
  // Nothing to watch or rate per video: the video columns of the long export stay empty.
  const auto long_csv = st::parse_csv(st::export_long_csv(store, id));
  for (const auto& row : long_csv.rows) EXPECT_EQ(row[column(long_csv, "video_index")], "");
}

TEST(StudyVideos, ADatabaseOfSchemaOneOpensWithTheDefinitionsVideoOrder) {
  const auto db = startle::test::scratch_dir("study-schema-1") / "study.sqlite";
  const auto ins = instrument();
  const auto definition = st::parse_study_definition(study_document("once", true, false), ins);
  {
    // The tables as startle's first study schema made them, with one participant and answer.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
    const std::string sql =
        "CREATE TABLE study_schema_version (version INTEGER NOT NULL); INSERT INTO study_schema_version VALUES (1);"
        "CREATE TABLE study_instruments (id INTEGER PRIMARY KEY, instrument_id TEXT NOT NULL, version TEXT NOT NULL, document TEXT NOT NULL,"
        " UNIQUE (instrument_id, version, document));"
        "CREATE TABLE study_studies (id INTEGER PRIMARY KEY, title TEXT NOT NULL, definition TEXT NOT NULL,"
        " instrument_ref INTEGER NOT NULL REFERENCES study_instruments(id), created_at TEXT NOT NULL);"
        "CREATE TABLE study_participants (id INTEGER PRIMARY KEY, study_id INTEGER NOT NULL REFERENCES study_studies(id),"
        " token TEXT NOT NULL UNIQUE, group_label TEXT NOT NULL, item_order TEXT NOT NULL, created_at TEXT NOT NULL,"
        " consented_at TEXT, completed_at TEXT);"
        "CREATE TABLE study_answers (id INTEGER PRIMARY KEY AUTOINCREMENT, participant_id INTEGER NOT NULL, item_id TEXT NOT NULL,"
        " value REAL NOT NULL, instrument_id TEXT NOT NULL, instrument_version TEXT NOT NULL, answered_at TEXT NOT NULL);"
        "CREATE TABLE study_comments (id INTEGER PRIMARY KEY AUTOINCREMENT, participant_id INTEGER NOT NULL, text TEXT NOT NULL,"
        " created_at TEXT NOT NULL);"
        "INSERT INTO study_instruments VALUES (1, 'pilot', '1', '" + st::instrument_to_json(ins).dump() + "');"
        "INSERT INTO study_studies VALUES (1, 'Videos', '" + st::study_definition_to_json(definition).dump() + "', 1, '2026-12-01T00:00:00.000Z');"
        "INSERT INTO study_participants VALUES (1, 1, '" + std::string(64, 'a') + "', 'expert', '[\"Q1\",\"Q2\"]',"
        " '2026-12-01T00:00:00.000Z', '2026-12-01T00:00:01.000Z', NULL);"
        "INSERT INTO study_answers VALUES (1, 1, 'Q1', 4, 'pilot', '1', '2026-12-01T00:00:02.000Z');";
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(raw);
    sqlite3_close(raw);
  }
  st::StudyStore store(db);
  const auto p = store.participant_by_token(std::string(64, 'a'));
  ASSERT_TRUE(p.has_value());
  EXPECT_TRUE(p->video_order.empty());
  EXPECT_EQ(st::video_order_of(*p, 3), (std::vector<std::size_t>{0, 1, 2}));
  ASSERT_EQ(store.answers_of(p->id).size(), 1u);
  EXPECT_FALSE(store.answers_of(p->id)[0].video.has_value());
  store.record_watched(p->token, 1);
  EXPECT_EQ(store.watched(p->id).count(1), 1u);
  // New participants of the old study get a stored order.
  EXPECT_EQ(store.add_participant(1, "expert").video_order.size(), 3u);
}
