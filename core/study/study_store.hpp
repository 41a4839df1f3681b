// SQLite persistence of studies, participants and answers, in tables of its own (study_*,
// schema version in study_schema_version) so it can share a database file with core/store.
// Answers and comments are append-only — a change is a new row, enforced by triggers — and
// each answer records the instrument id and version it was given against.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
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
  // The study's video indices in the order this participant sees them (see video_order_of).
  std::vector<std::size_t> video_order;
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
  // The study video (index in its definition) a per-video rating is about; none when rated once.
  std::optional<std::size_t> video;
};

// One answer as given: rated once (no video) or about one video of a per-video study.
struct AnswerInput {
  std::string item_id;
  double value = 0;
  std::optional<std::size_t> video;
};

struct CommentRow {
  std::int64_t id = 0;
  std::int64_t participant_id = 0;
  std::string text;
  std::string created_at;
};

class StudyStore {
 public:
  // 1: studies, participants, answers, comments. 2: per-participant video order, the video an
  // answer rates, and `study_watched` (a video played to the end).
  static constexpr int kSchemaVersion = 2;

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

  // Validates each answer (value against the study's instrument snapshot; `video` given exactly
  // when the study rates per video; with `require_watched`, the rated video — or, rated once,
  // every video — watched) and appends them all in one transaction: a bad one stores none.
  std::vector<AnswerRow> append_answers(const std::string& token, const std::vector<AnswerInput>& answers);
  AnswerRow append_answer(const std::string& token, const std::string& item_id, double value,
                          std::optional<std::size_t> video = std::nullopt);
  // The participant played the study's video `video` to the end; idempotent, the first time
  // counts. Returns when that was.
  std::string record_watched(const std::string& token, std::size_t video);
  // Video index -> when it was first watched to the end.
  std::map<std::size_t, std::string> watched(std::int64_t participant_id) const;
  CommentRow append_comment(const std::string& token, const std::string& text);

  // Full history, oldest first.
  std::vector<AnswerRow> answers(std::int64_t study_id) const;
  std::vector<AnswerRow> answers_of(std::int64_t participant_id) const;
  // The latest row per item (and video, when rated per video) for one participant.
  std::vector<AnswerRow> current_answers(std::int64_t participant_id) const;
  std::vector<CommentRow> comments(std::int64_t study_id) const;

 private:
  Participant require_open_participant(const std::string& token) const;
  void migrate();

  sqlite3* db_ = nullptr;
  mutable std::recursive_mutex mutex_;
};

// The participant's video order for a study with `video_count` videos: as stored, or the
// definition's order for a participant made before video orders were stored.
std::vector<std::size_t> video_order_of(const Participant& participant, std::size_t video_count);

// UTC now as ISO 8601 with milliseconds ("2026-12-13T09:30:00.123Z").
std::string utc_timestamp();

}  // namespace startle::study
