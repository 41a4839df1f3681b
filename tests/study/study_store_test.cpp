// Studies, participant links and append-only answers in SQLite.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <array>
#include <fstream>
#include <set>

#include "core/study/csv_table.hpp"
#include "core/study/group_comparison.hpp"
#include "core/study/study_export.hpp"
#include "core/study/study_results.hpp"
#include "core/study/study_store.hpp"
#include "core/study/token.hpp"
#include "tests/support/test_env.hpp"

namespace st = startle::study;
using nlohmann::json;

namespace {

st::Instrument instrument(const std::string& version = "1") {
  return st::parse_instrument(json::parse(R"({"id": "pilot", "version": ")" + version + R"(", "title": "Pilot",
      "scale": {"min": 1, "max": 5}, "subscales": [{"id": "s", "name": "S"}],
      "items": [{"id": "Q1", "text": "One?", "subscale": "s"}, {"id": "Q2", "text": "Two?", "subscale": "s", "reverse": true},
                {"id": "Q3", "text": "Three?"}]})"));
}

st::StudyDefinition definition(const st::Instrument& ins, bool randomize = false) {
  json doc = {{"title", "Pilot study"}, {"instrument", ins.id}, {"groups", {"expert", "non-expert"}},
              {"options", {{"required", {"Q1", "Q2"}}, {"randomize_item_order", randomize}}}};
  return st::parse_study_definition(doc, ins);
}

st::StudyError::Kind kind_of(auto&& f) {
  try {
    f();
  } catch (const st::StudyError& e) {
    return e.kind;
  }
  ADD_FAILURE() << "no StudyError thrown";
  return st::StudyError::Kind::invalid;
}

}  // namespace

TEST(Token, UnguessableAndWellFormed) {
  std::set<std::string> seen;
  for (int i = 0; i < 200; ++i) {
    const auto t = st::new_token();
    EXPECT_EQ(t.size(), 64u);
    EXPECT_TRUE(st::looks_like_token(t));
    EXPECT_TRUE(seen.insert(t).second);
  }
  // Roughly uniform hex digits over many tokens (a broken generator, e.g. all zeros, fails).
  std::array<int, 16> counts{};
  for (const auto& t : seen)
    for (char c : t) ++counts[c <= '9' ? c - '0' : c - 'a' + 10];
  for (int c : counts) EXPECT_GT(c, 200 * 64 / 16 / 2);
  EXPECT_FALSE(st::looks_like_token("abc"));
  EXPECT_FALSE(st::looks_like_token(std::string(64, 'g')));
  EXPECT_FALSE(st::looks_like_token("'; DROP TABLE study_answers; --" + std::string(40, 'a')));
  EXPECT_TRUE(st::constant_time_equal("abc", "abc"));
  EXPECT_FALSE(st::constant_time_equal("abc", "abd"));
}

TEST(StudyStore, ParticipantFlowAndAppendOnlyAnswers) {
  const auto db = startle::test::scratch_dir("study-store") / "study.sqlite";
  std::int64_t study_id = 0;
  std::string token_expert, token_novice;
  {
    st::StudyStore store(db);
    const auto ins = instrument();
    study_id = store.create_study(definition(ins), ins);
    auto expert = store.add_participant(study_id, "expert");
    auto novice = store.add_participant(study_id, "non-expert");
    token_expert = expert.token;
    token_novice = novice.token;
    EXPECT_NE(token_expert, token_novice);
    EXPECT_EQ(expert.item_order, (std::vector<std::string>{"Q1", "Q2", "Q3"}));
    EXPECT_EQ(kind_of([&] { store.add_participant(study_id, "martian"); }), st::StudyError::Kind::invalid);
    EXPECT_EQ(kind_of([&] { store.add_participant(study_id + 99, "expert"); }), st::StudyError::Kind::not_found);

    // Answers need consent first; out-of-range and unknown items are refused.
    EXPECT_EQ(kind_of([&] { store.append_answer(token_expert, "Q1", 4); }), st::StudyError::Kind::invalid);
    store.record_consent(token_expert);
    store.record_consent(token_expert);  // idempotent
    EXPECT_EQ(kind_of([&] { store.append_answer(token_expert, "Q1", 6); }), st::StudyError::Kind::invalid);
    EXPECT_EQ(kind_of([&] { store.append_answer(token_expert, "Q9", 3); }), st::StudyError::Kind::invalid);
    EXPECT_EQ(kind_of([&] { store.append_answer(std::string(64, 'a'), "Q1", 3); }), st::StudyError::Kind::not_found);
    store.append_answer(token_expert, "Q1", 2);
    store.append_answer(token_expert, "Q1", 5);  // a change: a new row
    EXPECT_EQ(kind_of([&] { store.record_completion(token_expert); }), st::StudyError::Kind::invalid);  // Q2 required
    store.append_answer(token_expert, "Q2", 1);
    const auto first = store.append_comment(token_expert, "The robot looked surprised.");
    const auto again = store.append_comment(token_expert, "The robot looked surprised.");  // sent twice
    EXPECT_EQ(again.id, first.id);
    EXPECT_EQ(store.comments(study_id).size(), 1u);
    const auto changed = store.append_comment(token_expert, "The robot looked very surprised.");
    EXPECT_NE(changed.id, first.id);
    EXPECT_EQ(store.comments(study_id).size(), 2u);
    store.record_completion(token_expert);
    // A used link cannot change anything any more.
    EXPECT_EQ(kind_of([&] { store.append_answer(token_expert, "Q3", 3); }), st::StudyError::Kind::conflict);
    EXPECT_EQ(kind_of([&] { store.record_completion(token_expert); }), st::StudyError::Kind::conflict);
    EXPECT_EQ(kind_of([&] { store.record_consent(token_expert); }), st::StudyError::Kind::conflict);

    store.record_consent(token_novice);
    store.append_answer(token_novice, "Q1", 3);
    store.append_answer(token_novice, "Q2", 4);
    store.append_answer(token_novice, "Q3", 2);
    store.record_completion(token_novice);
  }
  // Reopen: everything persisted, history included.
  st::StudyStore store(db);
  const auto p = store.participant_by_token(token_expert);
  ASSERT_TRUE(p.has_value());
  EXPECT_TRUE(p->completed_at.has_value());
  EXPECT_EQ(p->group, "expert");
  const auto history = store.answers_of(p->id);
  ASSERT_EQ(history.size(), 3u);
  EXPECT_EQ(history[0].value, 2);
  EXPECT_EQ(history[1].value, 5);
  EXPECT_EQ(history[0].instrument_id, "pilot");
  EXPECT_EQ(history[0].instrument_version, "1");
  const auto current = store.current_answers(p->id);
  ASSERT_EQ(current.size(), 2u);
  EXPECT_EQ(current[0].item_id, "Q1");
  EXPECT_EQ(current[0].value, 5);
  EXPECT_EQ(store.answers(study_id).size(), 6u);
  EXPECT_EQ(store.comments(study_id).size(), 2u);  // the comment and its changed version
  EXPECT_FALSE(store.participant_by_token("nope").has_value());

  // The database itself refuses to rewrite history.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(raw, "UPDATE study_answers SET value = 1", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(raw, "DELETE FROM study_answers", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(raw, "DELETE FROM study_comments", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);
  EXPECT_EQ(store.answers(study_id).size(), 6u);

  // Results: latest answers, reverse-keyed subscale, both groups.
  const auto r = st::study_results(store, study_id);
  ASSERT_EQ(r.participants.size(), 2u);
  EXPECT_EQ(r.items.items, (std::vector<std::string>{"Q1", "Q2", "Q3"}));
  EXPECT_EQ(r.items.values[0][0], 5.0);
  EXPECT_FALSE(r.items.values[0][2].has_value());
  ASSERT_EQ(r.subscales.size(), 1u);
  EXPECT_EQ(r.subscale_scores.values[0][0], (5.0 + (6 - 1)) / 2);
  EXPECT_EQ(r.subscale_scores.values[1][0], (3.0 + (6 - 4)) / 2);
  EXPECT_EQ(r.describe_item(0)[0].n, 1u);
  EXPECT_EQ(kind_of([&] { st::study_results(store, 999); }), st::StudyError::Kind::not_found);
}

TEST(StudyStore, InstrumentVersionIsRecordedPerStudy) {
  st::StudyStore store(":memory:");
  const auto v1 = instrument("1"), v2 = instrument("2");
  const auto a = store.create_study(definition(v1), v1);
  const auto b = store.create_study(definition(v2), v2);
  EXPECT_EQ(store.study(a)->instrument.version, "1");
  EXPECT_EQ(store.study(b)->instrument.version, "2");
  EXPECT_EQ(store.studies().size(), 2u);
  auto p = store.add_participant(b, "expert");
  store.record_consent(p.token);
  EXPECT_EQ(store.append_answer(p.token, "Q3", 1).instrument_version, "2");
}

TEST(StudyStore, RandomisedItemOrderIsAPermutationPerParticipant) {
  st::StudyStore store(":memory:");
  const auto ins = instrument();
  const auto id = store.create_study(definition(ins, true), ins);
  std::set<std::vector<std::string>> orders;
  for (int i = 0; i < 30; ++i) {
    auto order = store.add_participant(id, "expert").item_order;
    auto sorted = order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::vector<std::string>{"Q1", "Q2", "Q3"}));
    orders.insert(order);
  }
  EXPECT_GT(orders.size(), 1u);  // 30 draws from 6 orders are not all the same
}

TEST(StudyStore, RejectsANewerSchemaAndGarbageFiles) {
  const auto dir = startle::test::scratch_dir("study-store-schema");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "newer.sqlite").c_str(), &raw), SQLITE_OK);
    sqlite3_exec(raw, "CREATE TABLE study_schema_version (version INTEGER NOT NULL); INSERT INTO study_schema_version VALUES (99);",
                 nullptr, nullptr, nullptr);
    sqlite3_close(raw);
  }
  EXPECT_THROW(st::StudyStore(dir / "newer.sqlite"), st::StudyStoreError);
  std::ofstream(dir / "garbage.sqlite") << "this is not a database, just some text that is long enough to have a header";
  EXPECT_THROW(st::StudyStore(dir / "garbage.sqlite"), st::StudyStoreError);
  // A database shared with other tables (core/store) is fine.
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "shared.sqlite").c_str(), &raw), SQLITE_OK);
    sqlite3_exec(raw, "CREATE TABLE schema_version (version INTEGER); INSERT INTO schema_version VALUES (7);", nullptr, nullptr, nullptr);
    sqlite3_close(raw);
  }
  EXPECT_NO_THROW(st::StudyStore(dir / "shared.sqlite"));
}

TEST(StudyExport, WideCsvReadsBackAndLongCsvKeepsHistory) {
  st::StudyStore store(":memory:");
  const auto ins = instrument();
  const auto id = store.create_study(definition(ins), ins);
  const std::vector<std::pair<std::string, std::vector<double>>> people{
      {"expert", {5, 1, 4}}, {"expert", {4, 2, 3}}, {"non-expert", {2, 4, 1}}, {"non-expert", {3, 5, 2}}};
  for (const auto& [group, values] : people) {
    auto p = store.add_participant(id, group);
    store.record_consent(p.token);
    store.append_answer(p.token, "Q1", 3);  // changed below: history
    for (std::size_t i = 0; i < values.size(); ++i) store.append_answer(p.token, "Q" + std::to_string(i + 1), values[i]);
    store.record_completion(p.token);
  }
  store.add_participant(id, "expert");  // never answered: not in the wide export

  const auto results = st::study_results(store, id);
  const auto table = st::parse_csv(st::export_wide_csv(results));
  EXPECT_EQ(table.header, (std::vector<std::string>{"participant", "group", "Q1", "Q2", "Q3"}));
  ASSERT_EQ(table.rows.size(), 4u);
  const auto data = st::grouped_data_from_csv(table, "group");
  EXPECT_EQ(data.items, results.items.items);  // `participant` skipped as an id
  EXPECT_EQ(data.values, results.items.values);
  const auto a = st::compare_groups(data, "expert", "non-expert");
  const auto b = st::compare_groups(results.items, "expert", "non-expert");
  EXPECT_DOUBLE_EQ(a[0].student->t, b[0].student->t);

  const auto long_csv = st::parse_csv(st::export_long_csv(store, id));
  ASSERT_EQ(long_csv.rows.size(), 4u * 4u);
  std::size_t superseded = 0;
  for (const auto& row : long_csv.rows) superseded += row[5] == "0" ? 1 : 0;
  EXPECT_EQ(superseded, 4u);
  EXPECT_THROW(st::export_long_csv(store, 42), st::StudyError);
}
