// SQLite persistence of studies, participants and answers, in tables of its own (study_*,
// schema version in study_schema_version) so it can share a database file with core/store.
// Answers and comments are append-only — a change is a new row, enforced by triggers — and
// each answer records the instrument id and version it was given against.
#pragma once
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/study/instrument.hpp"
#include "core/study/study_model.hpp"

struct sqlite3;

namespace startle::study {

// A request the store refuses; `kind` says which HTTP-like class of problem it is.
class StudyError : public std::runtime_error {
 public:
  enum class Kind { invalid, not_found, conflict };
  StudyError(Kind k, const std::string& message) : std::runtime_error(message), kind(k) {}
  Kind kind;
};

// A database failure (cannot open, corrupt file, newer schema).
class StudyStoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StoredStudy {
  std::int64_t id = 0;
  StudyDefinition definition;
  Instrument instrument;  // the snapshot taken when the study was created
  std::string created_at;
};

struct Participant {
  std::int64_t id = 0;
  std::int64_t study_id = 0;
  std::string token;
  std::string group;
  std::vector<std::string> item_order;  // the order this participant sees the items in
  std::string created_at;
  std::optional<std::string> consented_at;
  std::optional<std::string> completed_at;
};

struct AnswerRow {
  std::int64_t id = 0;  // increasing: a later row for the same item supersedes an earlier one
  std::int64_t participant_id = 0;
  std::string item_id;
  double value = 0;
  std::string instrument_id;
  std::string instrument_version;
  std::string answered_at;
};

struct CommentRow {
  std::int64_t id = 0;
  std::int64_t participant_id = 0;
  std::string text;
  std::string created_at;
};

class StudyStore {
 public:
  static constexpr int kSchemaVersion = 1;

  // Opens (creating when absent) the database; ":memory:" for a private in-memory one.
  explicit StudyStore(const std::filesystem::path& database);
  ~StudyStore();
  StudyStore(const StudyStore&) = delete;
  StudyStore& operator=(const StudyStore&) = delete;

  std::int64_t create_study(const StudyDefinition& definition, const Instrument& instrument);
  std::optional<StoredStudy> study(std::int64_t id) const;
  std::vector<StoredStudy> studies() const;

  // A new participant link for one of the study's groups (StudyError::invalid for another).
  Participant add_participant(std::int64_t study_id, const std::string& group);
  std::optional<Participant> participant_by_token(const std::string& token) const;
  std::vector<Participant> participants(std::int64_t study_id) const;

  // Idempotent; completing requires consent and every required item answered
  // (StudyError::invalid, naming the missing items). Completed participants cannot change
  // anything any more (StudyError::conflict).
  Participant record_consent(const std::string& token);
  Participant record_completion(const std::string& token);

  // Validates the value against the study's instrument snapshot and appends it.
  AnswerRow append_answer(const std::string& token, const std::string& item_id, double value);
  CommentRow append_comment(const std::string& token, const std::string& text);

  // Full history, oldest first.
  std::vector<AnswerRow> answers(std::int64_t study_id) const;
  std::vector<AnswerRow> answers_of(std::int64_t participant_id) const;
  // The latest row per item for one participant.
  std::vector<AnswerRow> current_answers(std::int64_t participant_id) const;
  std::vector<CommentRow> comments(std::int64_t study_id) const;

 private:
  Participant require_open_participant(const std::string& token) const;
  void migrate();

  sqlite3* db_ = nullptr;
  mutable std::recursive_mutex mutex_;
};

// UTC now as ISO 8601 with milliseconds ("2026-12-13T09:30:00.123Z").
std::string utc_timestamp();

}  // namespace startle::study
