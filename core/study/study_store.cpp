#include "core/study/study_store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "core/study/token.hpp"

namespace startle::study {
namespace {

using nlohmann::json;

// One prepared statement; finalised on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK)
      throw StudyStoreError(std::string("study store: cannot prepare statement: ") + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(stmt_, i, v));
    return *this;
  }
  Statement& bind(int i, double v) {
    check(sqlite3_bind_double(stmt_, i, v));
    return *this;
  }
  Statement& bind(int i, const std::string& v) {
    check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind_null(int i) {
    check(sqlite3_bind_null(stmt_, i));
    return *this;
  }
  // True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw StudyStoreError(std::string("study store: ") + sqlite3_errmsg(db_));
  }
  std::int64_t integer(int col) const { return sqlite3_column_int64(stmt_, col); }
  double real(int col) const { return sqlite3_column_double(stmt_, col); }
  bool is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  std::string text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col))) : "";
  }
  std::optional<std::string> optional_text(int col) const {
    if (is_null(col)) return std::nullopt;
    return text(col);
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) throw StudyStoreError(std::string("study store: bind failed: ") + sqlite3_errmsg(db_));
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(sqlite3* db, const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    std::string message = error ? error : "unknown error";
    sqlite3_free(error);
    throw StudyStoreError("study store: " + message);
  }
}

// BEGIN IMMEDIATE … COMMIT, rolled back when the scope is left by an exception.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { exec(db_, "BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    exec(db_, "COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE IF NOT EXISTS study_instruments (
  id INTEGER PRIMARY KEY,
  instrument_id TEXT NOT NULL,
  version TEXT NOT NULL,
  document TEXT NOT NULL,
  UNIQUE (instrument_id, version, document)
);
CREATE TABLE IF NOT EXISTS study_studies (
  id INTEGER PRIMARY KEY,
  title TEXT NOT NULL,
  definition TEXT NOT NULL,
  instrument_ref INTEGER NOT NULL REFERENCES study_instruments(id),
  created_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS study_participants (
  id INTEGER PRIMARY KEY,
  study_id INTEGER NOT NULL REFERENCES study_studies(id),
  token TEXT NOT NULL UNIQUE,
  group_label TEXT NOT NULL,
  item_order TEXT NOT NULL,
  created_at TEXT NOT NULL,
  consented_at TEXT,
  completed_at TEXT
);
CREATE TABLE IF NOT EXISTS study_answers (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  participant_id INTEGER NOT NULL REFERENCES study_participants(id),
  item_id TEXT NOT NULL,
  value REAL NOT NULL,
  instrument_id TEXT NOT NULL,
  instrument_version TEXT NOT NULL,
  answered_at TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS study_answers_by_participant ON study_answers(participant_id, item_id, id);
CREATE TABLE IF NOT EXISTS study_comments (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  participant_id INTEGER NOT NULL REFERENCES study_participants(id),
  text TEXT NOT NULL,
  created_at TEXT NOT NULL
);
CREATE TRIGGER IF NOT EXISTS study_answers_append_only_update BEFORE UPDATE ON study_answers
  BEGIN SELECT RAISE(ABORT, 'study_answers is append-only'); END;
CREATE TRIGGER IF NOT EXISTS study_answers_append_only_delete BEFORE DELETE ON study_answers
  BEGIN SELECT RAISE(ABORT, 'study_answers is append-only'); END;
CREATE TRIGGER IF NOT EXISTS study_comments_append_only_update BEFORE UPDATE ON study_comments
  BEGIN SELECT RAISE(ABORT, 'study_comments is append-only'); END;
CREATE TRIGGER IF NOT EXISTS study_comments_append_only_delete BEFORE DELETE ON study_comments
  BEGIN SELECT RAISE(ABORT, 'study_comments is append-only'); END;
)sql";

// Per-participant video order, the video a per-video rating is about, and videos watched to the
// end (append-only like the answers: the first row per video counts).
constexpr const char* kSchemaV2 = R"sql(
ALTER TABLE study_participants ADD COLUMN video_order TEXT NOT NULL DEFAULT '[]';
ALTER TABLE study_answers ADD COLUMN video INTEGER;
CREATE TABLE IF NOT EXISTS study_watched (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  participant_id INTEGER NOT NULL REFERENCES study_participants(id),
  video INTEGER NOT NULL,
  watched_at TEXT NOT NULL,
  UNIQUE (participant_id, video)
);
CREATE TRIGGER IF NOT EXISTS study_watched_append_only_update BEFORE UPDATE ON study_watched
  BEGIN SELECT RAISE(ABORT, 'study_watched is append-only'); END;
CREATE TRIGGER IF NOT EXISTS study_watched_append_only_delete BEFORE DELETE ON study_watched
  BEGIN SELECT RAISE(ABORT, 'study_watched is append-only'); END;
)sql";

Participant read_participant(const Statement& s) {
  Participant p;
  p.id = s.integer(0);
  p.study_id = s.integer(1);
  p.token = s.text(2);
  p.group = s.text(3);
  p.item_order = json::parse(s.text(4)).get<std::vector<std::string>>();
  p.created_at = s.text(5);
  p.consented_at = s.optional_text(6);
  p.completed_at = s.optional_text(7);
  p.video_order = json::parse(s.text(8)).get<std::vector<std::size_t>>();
  return p;
}

constexpr const char* kParticipantColumns =
    "id, study_id, token, group_label, item_order, created_at, consented_at, completed_at, video_order";

AnswerRow read_answer(const Statement& s) {
  AnswerRow row{s.integer(0), s.integer(1), s.text(2), s.real(3), s.text(4), s.text(5), s.text(6), std::nullopt};
  if (!s.is_null(7)) row.video = static_cast<std::size_t>(s.integer(7));
  return row;
}

constexpr const char* kAnswerColumns =
    "a.id, a.participant_id, a.item_id, a.value, a.instrument_id, a.instrument_version, a.answered_at, a.video";

std::uint64_t secure_seed() {
  std::uint64_t seed = 0;
  for (auto b : secure_random_bytes(8)) seed = seed << 8 | b;
  return seed;
}

std::string joined(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

// "video 2 (\"Reaction 2\")" for messages: 1-based like the page shows it.
std::string video_label(const StudyDefinition& d, std::size_t video) {
  const auto& title = d.videos.at(video).title;
  return "video " + std::to_string(video + 1) + (title.empty() ? "" : " (\"" + title + "\")");
}

}  // namespace

std::vector<std::size_t> video_order_of(const Participant& participant, std::size_t video_count) {
  auto order = participant.video_order;
  auto sorted = order;
  std::sort(sorted.begin(), sorted.end());
  bool permutation = sorted.size() == video_count;
  for (std::size_t i = 0; permutation && i < sorted.size(); ++i) permutation = sorted[i] == i;
  if (permutation) return order;
  order.clear();
  for (std::size_t i = 0; i < video_count; ++i) order.push_back(i);
  return order;
}

std::string utc_timestamp() {
  const auto now = std::chrono::system_clock::now();
  const auto seconds = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

StudyStore::StudyStore(const std::filesystem::path& database) {
  if (database != ":memory:" && database.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(database.parent_path(), ec);
  }
  const int rc = sqlite3_open_v2(database.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StudyStoreError("cannot open study database " + database.string() + ": " + message);
  }
  sqlite3_busy_timeout(db_, 5000);
  try {
    exec(db_, "PRAGMA foreign_keys = ON");
    if (database != ":memory:") exec(db_, "PRAGMA journal_mode = WAL");
    migrate();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

StudyStore::~StudyStore() { sqlite3_close(db_); }

void StudyStore::migrate() {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  exec(db_, "CREATE TABLE IF NOT EXISTS study_schema_version (version INTEGER NOT NULL)");
  int version = 0;
  {
    Statement s(db_, "SELECT MAX(version) FROM study_schema_version");
    if (s.step() && !s.is_null(0)) version = static_cast<int>(s.integer(0));
  }
  if (version > kSchemaVersion)
    throw StudyStoreError("study database has schema version " + std::to_string(version) + ", newer than this startle (" +
                          std::to_string(kSchemaVersion) + ")");
  if (version < 1) {
    exec(db_, kSchemaV1);
    Statement(db_, "INSERT INTO study_schema_version (version) VALUES (1)").step();
  }
  if (version < 2) {
    exec(db_, kSchemaV2);
    Statement(db_, "INSERT INTO study_schema_version (version) VALUES (2)").step();
  }
  tx.commit();
}

std::int64_t StudyStore::create_study(const StudyDefinition& definition, const Instrument& instrument) {
  if (definition.instrument != instrument.id)
    throw StudyError(StudyError::Kind::invalid, "study names instrument '" + definition.instrument + "', not '" + instrument.id + "'");
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  const auto document = instrument_to_json(instrument).dump();
  Statement(db_, "INSERT OR IGNORE INTO study_instruments (instrument_id, version, document) VALUES (?, ?, ?)")
      .bind(1, instrument.id)
      .bind(2, instrument.version)
      .bind(3, document)
      .step();
  Statement find(db_, "SELECT id FROM study_instruments WHERE instrument_id = ? AND version = ? AND document = ?");
  find.bind(1, instrument.id).bind(2, instrument.version).bind(3, document);
  if (!find.step()) throw StudyStoreError("study store: instrument snapshot missing after insert");
  const auto instrument_ref = find.integer(0);
  Statement insert(db_, "INSERT INTO study_studies (title, definition, instrument_ref, created_at) VALUES (?, ?, ?, ?)");
  insert.bind(1, definition.title).bind(2, study_definition_to_json(definition).dump()).bind(3, instrument_ref).bind(4, utc_timestamp());
  insert.step();
  const auto id = sqlite3_last_insert_rowid(db_);
  tx.commit();
  return id;
}

std::optional<StoredStudy> StudyStore::study(std::int64_t id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "SELECT s.id, s.definition, i.document, s.created_at FROM study_studies s "
              "JOIN study_instruments i ON i.id = s.instrument_ref WHERE s.id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  StoredStudy out;
  out.id = s.integer(0);
  out.instrument = parse_instrument(json::parse(s.text(2)), "stored instrument");
  out.definition = parse_study_definition(json::parse(s.text(1)), out.instrument);
  out.created_at = s.text(3);
  return out;
}

std::vector<StoredStudy> StudyStore::studies() const {
  std::vector<std::int64_t> ids;
  {
    std::lock_guard lock(mutex_);
    Statement s(db_, "SELECT id FROM study_studies ORDER BY id");
    while (s.step()) ids.push_back(s.integer(0));
  }
  std::vector<StoredStudy> out;
  for (auto id : ids)
    if (auto st = study(id)) out.push_back(std::move(*st));
  return out;
}

Participant StudyStore::add_participant(std::int64_t study_id, const std::string& group) {
  const auto st = study(study_id);
  if (!st) throw StudyError(StudyError::Kind::not_found, "no study " + std::to_string(study_id));
  const auto& groups = st->definition.groups;
  if (std::find(groups.begin(), groups.end(), group) == groups.end())
    throw StudyError(StudyError::Kind::invalid, "group '" + group + "' is not one of the study's groups");
  Participant p;
  p.study_id = study_id;
  p.group = group;
  p.token = new_token();
  p.item_order = st->instrument.item_ids();
  std::mt19937_64 rng(secure_seed());
  if (st->definition.options.randomize_item_order) std::shuffle(p.item_order.begin(), p.item_order.end(), rng);
  for (std::size_t i = 0; i < st->definition.videos.size(); ++i) p.video_order.push_back(i);
  if (st->definition.options.randomize_video_order) std::shuffle(p.video_order.begin(), p.video_order.end(), rng);
  p.created_at = utc_timestamp();
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "INSERT INTO study_participants (study_id, token, group_label, item_order, created_at, video_order) "
              "VALUES (?, ?, ?, ?, ?, ?)");
  s.bind(1, study_id).bind(2, p.token).bind(3, group).bind(4, json(p.item_order).dump()).bind(5, p.created_at).bind(6, json(p.video_order).dump());
  s.step();
  p.id = sqlite3_last_insert_rowid(db_);
  return p;
}

std::optional<Participant> StudyStore::participant_by_token(const std::string& token) const {
  if (!looks_like_token(token)) return std::nullopt;
  std::lock_guard lock(mutex_);
  Statement s(db_, (std::string("SELECT ") + kParticipantColumns + " FROM study_participants WHERE token = ?").c_str());
  s.bind(1, token);
  if (!s.step()) return std::nullopt;
  auto p = read_participant(s);
  if (!constant_time_equal(p.token, token)) return std::nullopt;
  return p;
}

std::vector<Participant> StudyStore::participants(std::int64_t study_id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, (std::string("SELECT ") + kParticipantColumns + " FROM study_participants WHERE study_id = ? ORDER BY id").c_str());
  s.bind(1, study_id);
  std::vector<Participant> out;
  while (s.step()) out.push_back(read_participant(s));
  return out;
}

Participant StudyStore::require_open_participant(const std::string& token) const {
  auto p = participant_by_token(token);
  if (!p) throw StudyError(StudyError::Kind::not_found, "unknown participant link");
  if (p->completed_at) throw StudyError(StudyError::Kind::conflict, "this participant link has already been used to submit the questionnaire");
  return *p;
}

Participant StudyStore::record_consent(const std::string& token) {
  std::lock_guard lock(mutex_);
  auto p = require_open_participant(token);
  if (!p.consented_at) {
    p.consented_at = utc_timestamp();
    Statement s(db_, "UPDATE study_participants SET consented_at = ? WHERE id = ? AND consented_at IS NULL");
    s.bind(1, *p.consented_at).bind(2, p.id).step();
  }
  return p;
}

Participant StudyStore::record_completion(const std::string& token) {
  std::lock_guard lock(mutex_);
  auto p = require_open_participant(token);
  if (!p.consented_at) throw StudyError(StudyError::Kind::invalid, "consent has not been given");
  const auto st = study(p.study_id);
  if (!st) throw StudyStoreError("study store: participant of a missing study");
  const auto& d = st->definition;
  if (d.options.require_watched) {
    const auto seen = watched(p.id);
    std::vector<std::string> unwatched;
    for (std::size_t v = 0; v < d.videos.size(); ++v)
      if (!seen.count(v)) unwatched.push_back(video_label(d, v));
    if (!unwatched.empty()) throw StudyError(StudyError::Kind::invalid, "not watched to the end: " + joined(unwatched));
  }
  // Rated once: each required item once; per video: each required item for every video.
  std::vector<std::optional<std::size_t>> rated;
  if (d.options.ratings == RatingMode::per_video) {
    for (std::size_t v = 0; v < d.videos.size(); ++v) rated.emplace_back(v);
  } else {
    rated.emplace_back(std::nullopt);
  }
  std::vector<std::string> missing;
  const auto current = current_answers(p.id);
  for (const auto& video : rated)
    for (const auto& item : st->instrument.items) {
      if (!d.item_required(item.id)) continue;
      const bool answered = std::any_of(current.begin(), current.end(),
                                        [&](const AnswerRow& a) { return a.item_id == item.id && a.video == video; });
      if (!answered) missing.push_back(video ? item.id + " for " + video_label(d, *video) : item.id);
    }
  if (!missing.empty()) throw StudyError(StudyError::Kind::invalid, "required items not answered: " + joined(missing));
  p.completed_at = utc_timestamp();
  Statement s(db_, "UPDATE study_participants SET completed_at = ? WHERE id = ? AND completed_at IS NULL");
  s.bind(1, *p.completed_at).bind(2, p.id).step();
  return p;
}

std::vector<AnswerRow> StudyStore::append_answers(const std::string& token, const std::vector<AnswerInput>& answers) {
  std::lock_guard lock(mutex_);
  const auto p = require_open_participant(token);
  if (!p.consented_at) throw StudyError(StudyError::Kind::invalid, "consent has not been given");
  const auto st = study(p.study_id);
  if (!st) throw StudyStoreError("study store: participant of a missing study");
  const auto& d = st->definition;
  const bool per_video = d.options.ratings == RatingMode::per_video;
  const auto seen = d.options.require_watched ? watched(p.id) : std::map<std::size_t, std::string>{};
  // Every answer is checked before any is stored.
  for (const auto& a : answers) {
    try {
      validate_answer(st->instrument, a.item_id, a.value);
    } catch (const InstrumentError& e) {
      throw StudyError(StudyError::Kind::invalid, e.what());
    }
    if (per_video && !a.video) throw StudyError(StudyError::Kind::invalid, "this study rates each video: the answer needs its video");
    if (!per_video && a.video) throw StudyError(StudyError::Kind::invalid, "this study rates once after all videos: answers name no video");
    if (a.video && *a.video >= d.videos.size())
      throw StudyError(StudyError::Kind::invalid, "no video " + std::to_string(*a.video) + " in this study");
    if (!d.options.require_watched) continue;
    if (a.video && !seen.count(*a.video))
      throw StudyError(StudyError::Kind::invalid, "watch " + video_label(d, *a.video) + " to the end before rating it");
    if (!a.video && seen.size() < d.videos.size())
      throw StudyError(StudyError::Kind::invalid, "watch every video to the end before answering");
  }
  Transaction tx(db_);
  std::vector<AnswerRow> rows;
  for (const auto& a : answers) {
    AnswerRow row{0, p.id, a.item_id, a.value, st->instrument.id, st->instrument.version, utc_timestamp(), a.video};
    Statement s(db_,
                "INSERT INTO study_answers (participant_id, item_id, value, instrument_id, instrument_version, answered_at, video) "
                "VALUES (?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, row.participant_id).bind(2, row.item_id).bind(3, row.value).bind(4, row.instrument_id).bind(5, row.instrument_version).bind(6, row.answered_at);
    if (row.video) {
      s.bind(7, static_cast<std::int64_t>(*row.video));
    } else {
      s.bind_null(7);
    }
    s.step();
    row.id = sqlite3_last_insert_rowid(db_);
    rows.push_back(std::move(row));
  }
  tx.commit();
  return rows;
}

AnswerRow StudyStore::append_answer(const std::string& token, const std::string& item_id, double value,
                                    std::optional<std::size_t> video) {
  return append_answers(token, {{item_id, value, video}}).front();
}

std::string StudyStore::record_watched(const std::string& token, std::size_t video) {
  std::lock_guard lock(mutex_);
  const auto p = require_open_participant(token);
  if (!p.consented_at) throw StudyError(StudyError::Kind::invalid, "consent has not been given");
  const auto st = study(p.study_id);
  if (!st) throw StudyStoreError("study store: participant of a missing study");
  if (video >= st->definition.videos.size()) throw StudyError(StudyError::Kind::not_found, "no video " + std::to_string(video) + " in this study");
  Statement(db_, "INSERT OR IGNORE INTO study_watched (participant_id, video, watched_at) VALUES (?, ?, ?)")
      .bind(1, p.id)
      .bind(2, static_cast<std::int64_t>(video))
      .bind(3, utc_timestamp())
      .step();
  return watched(p.id).at(video);
}

std::map<std::size_t, std::string> StudyStore::watched(std::int64_t participant_id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT video, watched_at FROM study_watched WHERE participant_id = ? ORDER BY id");
  s.bind(1, participant_id);
  std::map<std::size_t, std::string> out;
  while (s.step()) out.emplace(static_cast<std::size_t>(s.integer(0)), s.text(1));
  return out;
}

CommentRow StudyStore::append_comment(const std::string& token, const std::string& text) {
  std::lock_guard lock(mutex_);
  const auto p = require_open_participant(token);
  if (!p.consented_at) throw StudyError(StudyError::Kind::invalid, "consent has not been given");
  const auto st = study(p.study_id);
  if (!st || !st->definition.options.comment) throw StudyError(StudyError::Kind::invalid, "this study takes no comments");
  if (text.size() > 10000) throw StudyError(StudyError::Kind::invalid, "comment longer than 10000 characters");
  {
    // The same text again (a page that sent it on blur and on submit, or after a reload) is the
    // comment already stored, not a second one; a changed text is a new row.
    Statement last(db_, "SELECT id, participant_id, text, created_at FROM study_comments WHERE participant_id = ? "
                        "ORDER BY id DESC LIMIT 1");
    last.bind(1, p.id);
    if (last.step() && last.text(2) == text) return {last.integer(0), last.integer(1), last.text(2), last.text(3)};
  }
  CommentRow row{0, p.id, text, utc_timestamp()};
  Statement s(db_, "INSERT INTO study_comments (participant_id, text, created_at) VALUES (?, ?, ?)");
  s.bind(1, row.participant_id).bind(2, row.text).bind(3, row.created_at).step();
  row.id = sqlite3_last_insert_rowid(db_);
  return row;
}

std::vector<AnswerRow> StudyStore::answers(std::int64_t study_id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, (std::string("SELECT ") + kAnswerColumns +
                    " FROM study_answers a JOIN study_participants p ON p.id = a.participant_id WHERE p.study_id = ? ORDER BY a.id")
                       .c_str());
  s.bind(1, study_id);
  std::vector<AnswerRow> out;
  while (s.step()) out.push_back(read_answer(s));
  return out;
}

std::vector<AnswerRow> StudyStore::answers_of(std::int64_t participant_id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, (std::string("SELECT ") + kAnswerColumns + " FROM study_answers a WHERE a.participant_id = ? ORDER BY a.id").c_str());
  s.bind(1, participant_id);
  std::vector<AnswerRow> out;
  while (s.step()) out.push_back(read_answer(s));
  return out;
}

std::vector<AnswerRow> StudyStore::current_answers(std::int64_t participant_id) const {
  std::map<std::pair<std::string, std::optional<std::size_t>>, AnswerRow> latest;
  for (auto& row : answers_of(participant_id)) latest[{row.item_id, row.video}] = row;  // ordered by id: last wins
  std::vector<AnswerRow> out;
  for (auto& [item, row] : latest) out.push_back(row);
  std::sort(out.begin(), out.end(), [](const AnswerRow& a, const AnswerRow& b) { return a.id < b.id; });
  return out;
}

std::vector<CommentRow> StudyStore::comments(std::int64_t study_id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "SELECT c.id, c.participant_id, c.text, c.created_at FROM study_comments c "
              "JOIN study_participants p ON p.id = c.participant_id WHERE p.study_id = ? ORDER BY c.id");
  s.bind(1, study_id);
  std::vector<CommentRow> out;
  while (s.step()) out.push_back({s.integer(0), s.integer(1), s.text(2), s.text(3)});
  return out;
}

}  // namespace startle::study
