// startle's record of a study (SQLite in WAL mode inside the data directory): sessions, trials,
// their events and stage timings, and an index of media files kept on disk next to the DB.
// The schema is versioned (PRAGMA user_version) and migrated forward on open. Thread-safe.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/store/sqlite_db.hpp"

namespace startle::store {

struct SessionInfo {
  std::string id;
  std::string participant;
  std::string condition;
  std::string notes;
  nlohmann::json metadata = nlohmann::json::object();
  double created_at = 0;  // unix seconds
  std::optional<double> ended_at;
};

struct TrialFilter {
  std::optional<std::string> session_id, scenario, status;  // exact
  std::optional<std::string> verdict;                       // case-insensitive, a part of it
  int limit = 100;
  int offset = 0;
};

struct MediaInfo {
  std::string trial_id;
  std::string name;  // file name inside the trial's media folder
  std::string kind;  // clip | image | speech | video | other
  std::string mime;
  std::filesystem::path path;
  std::int64_t bytes = 0;
};

// Trial status values.
inline constexpr const char* kRunning = "running";
inline constexpr const char* kDone = "done";
inline constexpr const char* kAborted = "aborted";
inline constexpr const char* kInterrupted = "interrupted";  // the process died during the trial

nlohmann::json to_json(const SessionInfo& s);
nlohmann::json to_json(const MediaInfo& m);

// Ids and media names become file names: letters, digits, '-', '_', '.', not starting with '.'.
bool is_safe_name(const std::string& s);

class Store {
 public:
  static constexpr int kSchemaVersion = 2;

  // Opens (creating) <data_dir>/startle.db, migrates it, and marks trials left running by a
  // previous process as interrupted.
  // `full_sync`: fsync every commit (durable across power loss); otherwise only across crashes.
  explicit Store(const std::filesystem::path& data_dir, bool full_sync = true);

  int schema_version();
  const std::filesystem::path& data_dir() const { return data_dir_; }
  int interrupted_at_open() const { return interrupted_at_open_; }

  SessionInfo create_session(const std::string& participant, const std::string& condition,
                             const std::string& notes, const nlohmann::json& metadata);
  std::optional<SessionInfo> session(const std::string& id);
  std::vector<SessionInfo> sessions();
  // Updates participant/condition/notes/metadata present in `patch`; false if unknown.
  bool update_session(const std::string& id, const nlohmann::json& patch);
  bool end_session(const std::string& id);

  void begin_trial(const std::string& id, const std::string& session_id, const std::string& scenario,
                   double started_at, const nlohmann::json& info);
  bool has_trial(const std::string& id);
  void record_event(const std::string& trial_id, std::int64_t seq, const std::string& type, double t,
                    const nlohmann::json& data);
  // Columns a stage fills in: verdict, sentence, azimuth_deg, fear_class, scenario, info (object).
  void update_trial(const std::string& id, const nlohmann::json& fields);
  void set_timings(const std::string& trial_id, const std::map<std::string, double>& timings_ms);
  MediaInfo add_media(const std::string& trial_id, const std::string& name, const std::string& kind,
                      const std::string& mime, const std::string& bytes);
  MediaInfo add_media_file(const std::string& trial_id, const std::string& name, const std::string& kind,
                           const std::string& mime, const std::filesystem::path& source);
  // Ends the trial in one transaction (status, reason, end time): after this returns the trial
  // is durable.
  void finish_trial(const std::string& id, const std::string& status, const std::string& reason, double ended_at);

  nlohmann::json trials(const TrialFilter& filter);  // {"trials": [...], "total": n}
  std::optional<nlohmann::json> trial(const std::string& id);  // row + events, timings, media
  std::optional<MediaInfo> media(const std::string& trial_id, const std::string& name);
  std::vector<MediaInfo> media_list(const std::string& trial_id);

  void add_survey(const std::string& session_id, const std::string& trial_id, const nlohmann::json& answers);
  nlohmann::json surveys(const std::string& session_id);

  std::string integrity_check();  // "ok" when the database is sound
  void checkpoint();              // folds the WAL into the main file (shutdown)

 private:
  void migrate();
  nlohmann::json trial_row(Statement& st);
  std::filesystem::path media_dir(const std::string& trial_id) const;
  MediaInfo index_media(const std::string& trial_id, const std::string& name, const std::string& kind,
                        const std::string& mime, const std::filesystem::path& file);

  std::filesystem::path data_dir_;
  std::mutex mutex_;
  std::unique_ptr<Database> db_;
  int interrupted_at_open_ = 0;
};

}  // namespace startle::store
