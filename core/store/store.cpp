#include "core/store/store.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <random>

#include "core/store/migrations.hpp"
#include "core/util/json_limits.hpp"

namespace startle::store {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string random_id(const char* prefix) {
  static std::mutex m;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(m);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%012llx", prefix, static_cast<unsigned long long>(rng() & 0xffffffffffffULL));
  return buf;
}

json parse_or_empty(const std::string& s) {
  auto j = json::parse(s, nullptr, false);
  return j.is_discarded() ? json::object() : j;
}

SessionInfo read_session(Statement& st) {
  SessionInfo s;
  s.id = st.text(0);
  s.participant = st.text(1);
  s.condition = st.text(2);
  s.notes = st.text(3);
  s.metadata = parse_or_empty(st.text(4));
  s.created_at = st.real(5);
  s.ended_at = st.optional_real(6);
  return s;
}

constexpr const char* kSessionCols = "id, participant, condition, notes, metadata, created_at, ended_at";
constexpr const char* kTrialCols =
    "id, session_id, scenario, status, started_at, ended_at, verdict, sentence, azimuth_deg, fear_class, "
    "abort_reason, info";

void write_file_atomically(const fs::path& file, const std::string& bytes) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw StoreError("cannot write " + tmp.string());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw StoreError("cannot write " + tmp.string());
  }
  fs::rename(tmp, file);
}

}  // namespace

bool is_safe_name(const std::string& s) {
  if (s.empty() || s.size() > 128 || s[0] == '.') return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  return true;
}

json to_json(const SessionInfo& s) {
  return {{"id", s.id},           {"participant", s.participant},
          {"condition", s.condition}, {"notes", s.notes},
          {"metadata", s.metadata}, {"created_at", s.created_at},
          {"ended_at", s.ended_at ? json(*s.ended_at) : json(nullptr)}};
}

json to_json(const MediaInfo& m) {
  return {{"trial_id", m.trial_id}, {"name", m.name}, {"kind", m.kind}, {"mime", m.mime}, {"bytes", m.bytes}};
}

Store::Store(const fs::path& data_dir, bool full_sync) : data_dir_(data_dir) {
  std::error_code ec;
  fs::create_directories(data_dir_ / "media", ec);
  if (ec) throw StoreError("cannot create data directory " + data_dir_.string() + ": " + ec.message());
  db_ = std::make_unique<Database>(data_dir_ / "startle.db");
  // WAL: readers never block the writer. A commit survives kill -9 once its WAL write reached
  // the OS; FULL also fsyncs it, so it survives power loss.
  db_->exec(std::string("PRAGMA journal_mode=WAL; PRAGMA foreign_keys=ON; PRAGMA synchronous=") +
            (full_sync ? "FULL;" : "NORMAL;"));
  migrate();
  auto st = db_->prepare("UPDATE trials SET status=?, abort_reason=? WHERE status=?");
  st.bind(1, kInterrupted).bind(2, "startle stopped during the trial").bind(3, kRunning).run();
  interrupted_at_open_ = static_cast<int>(db_->changes());
  if (interrupted_at_open_ > 0)
    spdlog::warn("store: {} trial(s) were running when startle last stopped; marked interrupted",
                 interrupted_at_open_);
}

void Store::migrate() {
  std::lock_guard lock(mutex_);
  auto version_of = [this] {
    auto st = db_->prepare("PRAGMA user_version");
    st.step();
    return static_cast<int>(st.int64(0));
  };
  const int current = version_of();
  const auto& list = migrations();
  if (current > static_cast<int>(list.size()))
    throw StoreError("database schema version " + std::to_string(current) + " is newer than this startle (" +
                     std::to_string(list.size()) + ")");
  for (int v = current; v < static_cast<int>(list.size()); ++v) {
    Transaction tx(*db_);
    db_->exec(list[static_cast<std::size_t>(v)]);
    db_->exec("PRAGMA user_version=" + std::to_string(v + 1));
    tx.commit();
    spdlog::info("store: migrated schema to version {}", v + 1);
  }
}

int Store::schema_version() {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("PRAGMA user_version");
  st.step();
  return static_cast<int>(st.int64(0));
}

SessionInfo Store::create_session(const std::string& participant, const std::string& condition,
                                  const std::string& notes, const json& metadata) {
  SessionInfo s;
  s.id = random_id("s-");
  s.participant = participant;
  s.condition = condition;
  s.notes = notes;
  s.metadata = metadata.is_object() ? metadata : json::object();
  s.created_at = now_s();
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("INSERT INTO sessions (id, participant, condition, notes, metadata, created_at) "
                         "VALUES (?, ?, ?, ?, ?, ?)");
  st.bind(1, s.id).bind(2, s.participant).bind(3, s.condition).bind(4, s.notes).bind(5, util::dump_safe(s.metadata));
  st.bind(6, s.created_at).run();
  return s;
}

std::optional<SessionInfo> Store::session(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare(std::string("SELECT ") + kSessionCols + " FROM sessions WHERE id=?");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_session(st);
}

std::vector<SessionInfo> Store::sessions() {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare(std::string("SELECT ") + kSessionCols + " FROM sessions ORDER BY created_at DESC");
  std::vector<SessionInfo> out;
  while (st.step()) out.push_back(read_session(st));
  return out;
}

bool Store::update_session(const std::string& id, const json& patch) {
  auto s = session(id);
  if (!s) return false;
  if (patch.contains("participant")) s->participant = patch.at("participant").get<std::string>();
  if (patch.contains("condition")) s->condition = patch.at("condition").get<std::string>();
  if (patch.contains("notes")) s->notes = patch.at("notes").get<std::string>();
  if (patch.contains("metadata")) s->metadata = patch.at("metadata");
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("UPDATE sessions SET participant=?, condition=?, notes=?, metadata=? WHERE id=?");
  st.bind(1, s->participant).bind(2, s->condition).bind(3, s->notes).bind(4, util::dump_safe(s->metadata)).bind(5, id).run();
  return true;
}

bool Store::end_session(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("UPDATE sessions SET ended_at=? WHERE id=? AND ended_at IS NULL");
  st.bind(1, now_s()).bind(2, id).run();
  if (db_->changes() > 0) return true;
  auto exists = db_->prepare("SELECT 1 FROM sessions WHERE id=?");
  exists.bind(1, id);
  return exists.step();
}

void Store::begin_trial(const std::string& id, const std::string& session_id, const std::string& scenario,
                        double started_at, const json& info) {
  if (!is_safe_name(id)) throw StoreError("bad trial id '" + id + "'");
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("INSERT INTO trials (id, session_id, scenario, status, started_at, info) VALUES (?, ?, ?, ?, ?, ?) "
                         "ON CONFLICT(id) DO NOTHING");
  st.bind(1, id);
  if (session_id.empty()) st.bind_null(2);
  else st.bind(2, session_id);
  st.bind(3, scenario).bind(4, kRunning).bind(5, started_at).bind(6, util::dump_safe(info)).run();
}

bool Store::has_trial(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("SELECT 1 FROM trials WHERE id=?");
  st.bind(1, id);
  return st.step();
}

void Store::record_event(const std::string& trial_id, std::int64_t seq, const std::string& type, double t,
                         const json& data) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("INSERT OR REPLACE INTO events (trial_id, seq, type, t, data) VALUES (?, ?, ?, ?, ?)");
  st.bind(1, trial_id).bind(2, seq).bind(3, type).bind(4, t).bind(5, util::dump_safe(data)).run();
}

void Store::update_trial(const std::string& id, const json& fields) {
  static const std::vector<std::string> text_cols = {"verdict", "sentence", "fear_class", "scenario"};
  std::lock_guard lock(mutex_);
  Transaction tx(*db_);
  for (const auto& col : text_cols) {
    if (!fields.contains(col) || !fields[col].is_string()) continue;
    auto st = db_->prepare("UPDATE trials SET " + col + "=? WHERE id=?");
    st.bind(1, fields[col].get<std::string>()).bind(2, id).run();
  }
  if (fields.contains("azimuth_deg") && fields["azimuth_deg"].is_number()) {
    auto st = db_->prepare("UPDATE trials SET azimuth_deg=? WHERE id=?");
    st.bind(1, fields["azimuth_deg"].get<double>()).bind(2, id).run();
  }
  if (fields.contains("info") && fields["info"].is_object()) {
    auto st = db_->prepare("UPDATE trials SET info=? WHERE id=?");
    st.bind(1, util::dump_safe(fields["info"])).bind(2, id).run();
  }
  tx.commit();
}

void Store::set_timings(const std::string& trial_id, const std::map<std::string, double>& timings_ms) {
  std::lock_guard lock(mutex_);
  Transaction tx(*db_);
  auto st = db_->prepare("INSERT OR REPLACE INTO timings (trial_id, stage, ms) VALUES (?, ?, ?)");
  for (const auto& [stage, ms] : timings_ms) {
    st.reset();
    st.bind(1, trial_id).bind(2, stage).bind(3, ms).run();
  }
  tx.commit();
}

fs::path Store::media_dir(const std::string& trial_id) const {
  if (!is_safe_name(trial_id)) throw StoreError("bad trial id '" + trial_id + "'");
  return data_dir_ / "media" / trial_id;
}

MediaInfo Store::index_media(const std::string& trial_id, const std::string& name, const std::string& kind,
                             const std::string& mime, const fs::path& file) {
  MediaInfo m{trial_id, name, kind, mime, file, static_cast<std::int64_t>(fs::file_size(file))};
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("INSERT OR REPLACE INTO media (trial_id, name, kind, mime, path, bytes) VALUES (?, ?, ?, ?, ?, ?)");
  st.bind(1, trial_id).bind(2, name).bind(3, kind).bind(4, mime);
  st.bind(5, fs::relative(file, data_dir_).string()).bind(6, m.bytes).run();
  return m;
}

MediaInfo Store::add_media(const std::string& trial_id, const std::string& name, const std::string& kind,
                           const std::string& mime, const std::string& bytes) {
  if (!is_safe_name(name)) throw StoreError("bad media name '" + name + "'");
  const fs::path dir = media_dir(trial_id);
  fs::create_directories(dir);
  write_file_atomically(dir / name, bytes);
  return index_media(trial_id, name, kind, mime, dir / name);
}

MediaInfo Store::add_media_file(const std::string& trial_id, const std::string& name, const std::string& kind,
                                const std::string& mime, const fs::path& source) {
  if (!is_safe_name(name)) throw StoreError("bad media name '" + name + "'");
  const fs::path dir = media_dir(trial_id);
  fs::create_directories(dir);
  const fs::path tmp = (dir / name).string() + ".tmp";
  std::error_code ec;
  fs::copy_file(source, tmp, fs::copy_options::overwrite_existing, ec);
  if (ec) throw StoreError("cannot copy " + source.string() + ": " + ec.message());
  fs::rename(tmp, dir / name);
  return index_media(trial_id, name, kind, mime, dir / name);
}

void Store::finish_trial(const std::string& id, const std::string& status, const std::string& reason,
                         double ended_at) {
  std::lock_guard lock(mutex_);
  Transaction tx(*db_);
  auto st = db_->prepare("UPDATE trials SET status=?, abort_reason=?, ended_at=? WHERE id=?");
  st.bind(1, status);
  if (reason.empty()) st.bind_null(2);
  else st.bind(2, reason);
  st.bind(3, ended_at).bind(4, id).run();
  tx.commit();
}

json Store::trial_row(Statement& st) {
  auto opt = [](const std::optional<std::string>& s) { return s ? json(*s) : json(nullptr); };
  auto optr = [](const std::optional<double>& d) { return d ? json(*d) : json(nullptr); };
  return {{"id", st.text(0)},
          {"session_id", opt(st.optional_text(1))},
          {"scenario", st.text(2)},
          {"status", st.text(3)},
          {"started_at", st.real(4)},
          {"ended_at", optr(st.optional_real(5))},
          {"verdict", opt(st.optional_text(6))},
          {"sentence", opt(st.optional_text(7))},
          {"azimuth_deg", optr(st.optional_real(8))},
          {"fear_class", opt(st.optional_text(9))},
          {"abort_reason", opt(st.optional_text(10))},
          {"info", parse_or_empty(st.text(11))}};
}

json Store::trials(const TrialFilter& f) {
  std::string where = " WHERE 1=1";
  std::vector<std::string> args;
  auto add = [&](const char* col, const std::optional<std::string>& v) {
    if (!v) return;
    where += std::string(" AND ") + col + "=?";
    args.push_back(*v);
  };
  add("session_id", f.session_id);
  add("scenario", f.scenario);
  add("status", f.status);
  if (f.verdict) {  // what people type: any case, any part ("not in" finds "not in view")
    where += " AND instr(lower(verdict), lower(?)) > 0";
    args.push_back(*f.verdict);
  }
  std::lock_guard lock(mutex_);
  auto count = db_->prepare("SELECT COUNT(*) FROM trials" + where);
  for (std::size_t i = 0; i < args.size(); ++i) count.bind(static_cast<int>(i + 1), args[i]);
  count.step();
  const auto total = count.int64(0);
  auto st = db_->prepare(std::string("SELECT ") + kTrialCols + " FROM trials" + where +
                         " ORDER BY started_at DESC, id LIMIT ? OFFSET ?");
  int i = 1;
  for (const auto& a : args) st.bind(i++, a);
  st.bind(i, f.limit);
  st.bind(i + 1, f.offset);
  json list = json::array();
  while (st.step()) list.push_back(trial_row(st));
  return {{"trials", list}, {"total", total}, {"limit", f.limit}, {"offset", f.offset}};
}

std::optional<json> Store::trial(const std::string& id) {
  json out;
  {
    std::lock_guard lock(mutex_);
    auto st = db_->prepare(std::string("SELECT ") + kTrialCols + " FROM trials WHERE id=?");
    st.bind(1, id);
    if (!st.step()) return std::nullopt;
    out = trial_row(st);
    out["stages"] = json::object();
    out["scores"] = nullptr;
    json events = json::array();
    auto ev = db_->prepare("SELECT seq, type, t, data FROM events WHERE trial_id=? ORDER BY seq");
    ev.bind(1, id);
    while (ev.step()) {
      json e = {{"seq", ev.int64(0)}, {"type", ev.text(1)}, {"t", ev.real(2)}, {"data", parse_or_empty(ev.text(3))}};
      // The latest payload of each stage, for clients that want the result without replaying.
      static const std::vector<std::string> stages = {"loud_sound", "sound_direction", "sound_classes", "scores",
                                                      "verdict", "motion_planned", "speech"};
      for (const auto& s : stages)
        if (e["type"] == s) out["stages"][s] = e["data"];
      if (e["type"] == "scores") out["scores"] = e["data"];
      events.push_back(std::move(e));
    }
    out["events"] = std::move(events);
    json timings = json::object();
    auto tm = db_->prepare("SELECT stage, ms FROM timings WHERE trial_id=? ORDER BY stage");
    tm.bind(1, id);
    while (tm.step()) timings[tm.text(0)] = tm.real(1);
    out["timings_ms"] = std::move(timings);
  }
  json media = json::array();
  for (const auto& m : media_list(id)) media.push_back(to_json(m));
  out["media"] = std::move(media);
  return out;
}

std::optional<MediaInfo> Store::media(const std::string& trial_id, const std::string& name) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("SELECT name, kind, mime, path, bytes FROM media WHERE trial_id=? AND name=?");
  st.bind(1, trial_id).bind(2, name);
  if (!st.step()) return std::nullopt;
  return MediaInfo{trial_id, st.text(0), st.text(1), st.text(2), data_dir_ / st.text(3), st.int64(4)};
}

std::vector<MediaInfo> Store::media_list(const std::string& trial_id) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("SELECT name, kind, mime, path, bytes FROM media WHERE trial_id=? ORDER BY name");
  st.bind(1, trial_id);
  std::vector<MediaInfo> out;
  while (st.step()) out.push_back({trial_id, st.text(0), st.text(1), st.text(2), data_dir_ / st.text(3), st.int64(4)});
  return out;
}

void Store::add_survey(const std::string& session_id, const std::string& trial_id, const json& answers) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("INSERT INTO surveys (session_id, trial_id, answers, created_at) VALUES (?, ?, ?, ?)");
  st.bind(1, session_id);
  if (trial_id.empty()) st.bind_null(2);
  else st.bind(2, trial_id);
  st.bind(3, util::dump_safe(answers)).bind(4, now_s()).run();
}

json Store::surveys(const std::string& session_id) {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("SELECT id, trial_id, answers, created_at FROM surveys WHERE session_id=? ORDER BY id");
  st.bind(1, session_id);
  json out = json::array();
  while (st.step()) {
    auto trial = st.optional_text(1);
    out.push_back({{"id", st.int64(0)}, {"trial_id", trial ? json(*trial) : json(nullptr)},
                   {"answers", parse_or_empty(st.text(2))}, {"created_at", st.real(3)}});
  }
  return out;
}

std::string Store::integrity_check() {
  std::lock_guard lock(mutex_);
  auto st = db_->prepare("PRAGMA integrity_check");
  std::string out;
  while (st.step()) out += (out.empty() ? "" : "; ") + st.text(0);
  return out;
}

void Store::checkpoint() {
  std::lock_guard lock(mutex_);
  db_->exec("PRAGMA wal_checkpoint(TRUNCATE)");
}

}  // namespace startle::store
