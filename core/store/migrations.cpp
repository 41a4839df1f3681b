#include "core/store/migrations.hpp"

namespace startle::store {

const std::vector<std::string_view>& migrations() {
  static const std::vector<std::string_view> list = {
      // 1: sessions, trials, events, timings, media index.
      R"sql(
CREATE TABLE sessions (
  id TEXT PRIMARY KEY,
  participant TEXT NOT NULL DEFAULT '',
  condition TEXT NOT NULL DEFAULT '',
  notes TEXT NOT NULL DEFAULT '',
  metadata TEXT NOT NULL DEFAULT '{}',
  created_at REAL NOT NULL,
  ended_at REAL
);
CREATE TABLE trials (
  id TEXT PRIMARY KEY,
  session_id TEXT REFERENCES sessions(id),
  scenario TEXT NOT NULL DEFAULT '',
  status TEXT NOT NULL,
  started_at REAL NOT NULL,
  ended_at REAL,
  verdict TEXT,
  sentence TEXT,
  azimuth_deg REAL,
  fear_class TEXT,
  abort_reason TEXT,
  info TEXT NOT NULL DEFAULT '{}'
);
CREATE INDEX trials_session ON trials(session_id);
CREATE INDEX trials_started ON trials(started_at);
CREATE TABLE events (
  trial_id TEXT NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  type TEXT NOT NULL,
  t REAL NOT NULL,
  data TEXT NOT NULL,
  PRIMARY KEY (trial_id, seq)
);
CREATE TABLE timings (
  trial_id TEXT NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  stage TEXT NOT NULL,
  ms REAL NOT NULL,
  PRIMARY KEY (trial_id, stage)
);
CREATE TABLE media (
  trial_id TEXT NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  kind TEXT NOT NULL,
  mime TEXT NOT NULL,
  path TEXT NOT NULL,
  bytes INTEGER NOT NULL,
  PRIMARY KEY (trial_id, name)
);
)sql",
      // 2: questionnaire answers per session (and optionally per trial).
      R"sql(
CREATE TABLE surveys (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  session_id TEXT NOT NULL REFERENCES sessions(id),
  trial_id TEXT REFERENCES trials(id),
  answers TEXT NOT NULL,
  created_at REAL NOT NULL
);
CREATE INDEX surveys_session ON surveys(session_id);
)sql",
  };
  return list;
}

}  // namespace startle::store
