// The SQLite store: migrations, sessions, trials with events/timings/media, filters, reopening,
// interrupted trials, and durability when the writing process is killed with SIGKILL.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "core/store/migrations.hpp"
#include "core/store/store.hpp"
#include "core/store/trial_recorder.hpp"
#include "server/events/event_json.hpp"
#include "tests/support/test_env.hpp"

namespace startle::store {
namespace {
using nlohmann::json;

TEST(Store, MigratesToTheLatestVersionAndReopens) {
  const auto dir = test::scratch_dir("store-migrate");
  {
    Store s(dir);
    EXPECT_EQ(s.schema_version(), Store::kSchemaVersion);
    EXPECT_EQ(static_cast<int>(migrations().size()), Store::kSchemaVersion);
    EXPECT_EQ(s.integrity_check(), "ok");
  }
  Store again(dir);
  EXPECT_EQ(again.schema_version(), Store::kSchemaVersion);
}

TEST(Store, MigratesAnOlderDatabaseForward) {
  const auto dir = test::scratch_dir("store-old");
  {
    Database db(dir / "startle.db");
    db.exec(migrations()[0]);
    db.exec("PRAGMA user_version=1");
    db.exec("INSERT INTO sessions (id, created_at) VALUES ('s-old', 1.0)");
  }
  Store s(dir);
  EXPECT_EQ(s.schema_version(), Store::kSchemaVersion);
  ASSERT_TRUE(s.session("s-old"));
  s.add_survey("s-old", "", {{"q1", 3}});  // the table migration 2 added
  EXPECT_EQ(s.surveys("s-old").size(), 1u);
}

TEST(Store, RefusesADatabaseFromANewerStartle) {
  const auto dir = test::scratch_dir("store-newer");
  {
    Database db(dir / "startle.db");
    db.exec("PRAGMA user_version=99");
  }
  EXPECT_THROW(Store s(dir), StoreError);
}

TEST(Store, SessionsCreateUpdateEnd) {
  Store s(test::scratch_dir("store-sessions"));
  auto a = s.create_session("P01", "sound-only", "first", {{"age", 31}});
  EXPECT_EQ(a.id.rfind("s-", 0), 0u);
  ASSERT_TRUE(s.update_session(a.id, {{"notes", "changed"}, {"metadata", {{"age", 32}}}}));
  auto got = s.session(a.id);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->participant, "P01");
  EXPECT_EQ(got->notes, "changed");
  EXPECT_EQ(got->metadata["age"], 32);
  EXPECT_FALSE(got->ended_at);
  EXPECT_TRUE(s.end_session(a.id));
  EXPECT_TRUE(s.session(a.id)->ended_at);
  EXPECT_FALSE(s.update_session("s-missing", {{"notes", "x"}}));
  EXPECT_FALSE(s.end_session("s-missing"));
  EXPECT_EQ(s.sessions().size(), 1u);
}

TEST(Store, TrialWithEventsTimingsAndMedia) {
  const auto dir = test::scratch_dir("store-trial");
  Store s(dir);
  auto session = s.create_session("P02", "", "", {});
  s.begin_trial("t-1", session.id, "dog_left", 100.0, {{"scenario", "dog_left"}});
  s.record_event("t-1", 5, "loud_sound", 0.0, {{"azimuth_deg", 42.5}});
  s.record_event("t-1", 9, "verdict", 1.2, {{"verdict", "dog"}});
  s.update_trial("t-1", {{"azimuth_deg", 42.5}, {"verdict", "dog"}, {"sentence", "I think it was the dog."}});
  s.set_timings("t-1", {{"onset_to_first_command", 12.5}, {"classify", 80.0}});
  const std::string jpeg = "\xff\xd8 fake but stored verbatim \xff\xd9";
  auto m = s.add_media("t-1", "view0.jpg", "image", "image/jpeg", jpeg);
  EXPECT_EQ(m.bytes, static_cast<std::int64_t>(jpeg.size()));
  s.finish_trial("t-1", kDone, "", 101.5);

  auto t = s.trial("t-1");
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)["status"], "done");
  EXPECT_EQ((*t)["session_id"], session.id);
  EXPECT_EQ((*t)["verdict"], "dog");
  EXPECT_DOUBLE_EQ((*t)["azimuth_deg"].get<double>(), 42.5);
  ASSERT_EQ((*t)["events"].size(), 2u);
  EXPECT_EQ((*t)["events"][0]["seq"], 5);
  EXPECT_EQ((*t)["events"][1]["type"], "verdict");
  EXPECT_EQ((*t)["stages"]["loud_sound"]["azimuth_deg"], 42.5);
  EXPECT_DOUBLE_EQ((*t)["timings_ms"]["classify"].get<double>(), 80.0);
  ASSERT_EQ((*t)["media"].size(), 1u);
  auto media = s.media("t-1", "view0.jpg");
  ASSERT_TRUE(media);
  std::ifstream in(media->path, std::ios::binary);
  std::string back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(back, jpeg);
  EXPECT_FALSE(s.trial("t-none"));
}

TEST(Store, FiltersAndPagesTrials) {
  Store s(test::scratch_dir("store-filter"));
  auto a = s.create_session("A", "", "", {});
  for (int i = 0; i < 7; ++i) {
    const std::string id = "t-" + std::to_string(i);
    s.begin_trial(id, i < 4 ? a.id : "", i % 2 ? "dog" : "window", 10.0 + i, {});
    s.update_trial(id, {{"verdict", i % 3 ? "dog" : "not in view"}});
    s.finish_trial(id, i == 6 ? kAborted : kDone, i == 6 ? "operator stop" : "", 20.0 + i);
  }
  EXPECT_EQ(s.trials({})["total"], 7);
  TrialFilter f;
  f.session_id = a.id;
  EXPECT_EQ(s.trials(f)["total"], 4);
  f = {};
  f.scenario = "dog";
  EXPECT_EQ(s.trials(f)["total"], 3);
  f = {};
  f.verdict = "not in view";
  EXPECT_EQ(s.trials(f)["total"], 3);  // 0, 3, 6
  f.verdict = "Not In";  // any case, a part of it
  EXPECT_EQ(s.trials(f)["total"], 3);
  f.verdict = "DOG";
  EXPECT_EQ(s.trials(f)["total"], 4);
  f.verdict = "cat";
  EXPECT_EQ(s.trials(f)["total"], 0);
  f = {};
  f.status = "aborted";
  auto aborted = s.trials(f);
  ASSERT_EQ(aborted["trials"].size(), 1u);
  EXPECT_EQ(aborted["trials"][0]["abort_reason"], "operator stop");
  f = {};
  f.limit = 3;
  f.offset = 5;
  auto page = s.trials(f);
  EXPECT_EQ(page["total"], 7);
  ASSERT_EQ(page["trials"].size(), 2u);
  EXPECT_EQ(page["trials"][0]["id"], "t-1");  // newest first
}

TEST(Store, RejectsUnsafeIdsAndNames) {
  Store s(test::scratch_dir("store-names"));
  EXPECT_THROW(s.begin_trial("../evil", "", "", 0, {}), StoreError);
  s.begin_trial("t-ok", "", "", 0, {});
  EXPECT_THROW(s.add_media("t-ok", "../x.jpg", "image", "image/jpeg", "x"), StoreError);
  EXPECT_THROW(s.add_media("t-ok", ".hidden", "image", "image/jpeg", "x"), StoreError);
  EXPECT_FALSE(is_safe_name(""));
  EXPECT_FALSE(is_safe_name("a/b"));
  EXPECT_TRUE(is_safe_name("view0.jpg"));
}

TEST(Store, RunningTrialsBecomeInterruptedOnReopen) {
  const auto dir = test::scratch_dir("store-interrupted");
  {
    Store s(dir);
    s.begin_trial("t-done", "", "", 1, {});
    s.finish_trial("t-done", kDone, "", 2);
    s.begin_trial("t-half", "", "", 3, {});
  }
  Store s(dir);
  EXPECT_EQ(s.interrupted_at_open(), 1);
  EXPECT_EQ((*s.trial("t-half"))["status"], "interrupted");
  EXPECT_EQ((*s.trial("t-done"))["status"], "done");
}

template <typename P>
pipeline::TrialEvent event(std::int64_t seq, const std::string& trial, P payload) {
  auto e = pipeline::make_event(trial, 0.1 * static_cast<double>(seq), std::move(payload));
  e.seq = seq;
  return e;
}
// As the server records: with the event's JSON from the one converter.
bool record(TrialRecorder& rec, const pipeline::TrialEvent& e) { return rec.record(e, server::event_data(e)); }
namespace payload = pipeline::payload;

TEST(TrialRecorder, TurnsAnEventSequenceIntoAStoredTrial) {
  const auto dir = test::scratch_dir("recorder");
  Store s(dir);
  auto session = s.create_session("P", "", "", {});
  TrialRecorder rec(s, [&] { return session.id; });
  const std::string wav = (dir / "speech_src.wav").string();
  std::ofstream(wav) << "RIFF fake wav";
  std::int64_t seq = 1;
  payload::TrialStarted started;
  started.scenario = "dog_left";
  ASSERT_TRUE(record(rec, event(seq++, "t-9", started)));
  payload::SoundOnset sound;
  sound.sound.azimuth_deg = -30.0;
  sound.sound.confidence = 0.9;
  record(rec, event(seq++, "t-9", sound));
  payload::MotionPlanned motion;
  motion.fear_class = "protect_head";
  record(rec, event(seq++, "t-9", motion));
  for (int v = 0; v < 3; ++v) {
    payload::Frame frame;
    frame.view = v;
    frame.head_yaw_deg = -30.0 + 15 * (v - 1);
    auto f = event(seq++, "t-9", frame);
    f.jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::vector<std::uint8_t>{0xff, 0xd8, std::uint8_t(v), 0xff, 0xd9});
    record(rec, f);
  }
  payload::Scores scores;
  fusion::PairScore pair;
  pair.sound = "dog_bark";
  pair.object = pair.instance = "dog";
  pair.score = 0.7;
  scores.pairs = {pair};
  record(rec, event(seq++, "t-9", scores));
  payload::Verdict verdict;
  verdict.verdict.in_view = true;
  verdict.verdict.object = "dog";
  verdict.sentence = "I think it was the dog.";
  record(rec, event(seq++, "t-9", verdict));
  record(rec, event(seq++, "t-9", payload::Speech{"I think it was the dog.", wav, 1.2}));
  payload::Timings timings;
  timings.timings.onset_to_first_command_ms = 9.0;
  record(rec, event(seq++, "t-9", timings));
  payload::TrialDone done;
  done.verdict = "dog";
  done.sentence = verdict.sentence;
  done.timings = timings.timings;
  record(rec, event(seq++, "t-9", done));
  record(rec, event(seq++, "", payload::AudioLevel{}));  // not a trial event: not stored

  auto t = s.trial("t-9");
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)["status"], "done");
  EXPECT_EQ((*t)["scenario"], "dog_left");
  EXPECT_EQ((*t)["session_id"], session.id);
  EXPECT_EQ((*t)["verdict"], "dog");
  EXPECT_EQ((*t)["sentence"], "I think it was the dog.");
  EXPECT_EQ((*t)["fear_class"], "protect_head");
  EXPECT_DOUBLE_EQ((*t)["azimuth_deg"].get<double>(), -30.0);
  EXPECT_EQ((*t)["events"].size(), static_cast<std::size_t>(seq - 2));
  EXPECT_DOUBLE_EQ((*t)["timings_ms"]["onset_to_first_command_ms"].get<double>(), 9.0);
  std::vector<std::string> names;
  for (const auto& m : (*t)["media"]) names.push_back(m["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"speech.wav", "view0.jpg", "view1.jpg", "view2.jpg"}));
  EXPECT_EQ(s.media("t-9", "speech.wav")->kind, "speech");
  // Each stored event is the payload as the server streams it.
  int verdicts = 0;
  for (const auto& stored : (*t)["events"])
    if (stored["type"] == "verdict") {
      ++verdicts;
      EXPECT_EQ(stored["data"]["sentence"], "I think it was the dog.");
      EXPECT_EQ(stored["data"]["verdict"], "dog");
    }
  EXPECT_EQ(verdicts, 1);
}

TEST(TrialRecorder, AbortedTrialKeepsItsReason) {
  Store s(test::scratch_dir("recorder-abort"));
  TrialRecorder rec(s, nullptr);
  record(rec, event(1, "t-a", payload::TrialStarted{}));
  record(rec, event(2, "t-a", payload::TrialAborted{"robot lost", "capturing"}));
  auto t = s.trial("t-a");
  EXPECT_EQ((*t)["status"], "aborted");
  EXPECT_EQ((*t)["abort_reason"], "robot lost");
  EXPECT_EQ((*t)["session_id"], nullptr);
}

// The fear module publishes state(triggered) and state(reacting) with the trial id before
// trial_started: the scenario and start info still come from trial_started, and a sound ignored
// during the trial does not overwrite the trial's azimuth.
TEST(TrialRecorder, StateEventsBeforeTrialStartedStillGetTheScenario) {
  Store s(test::scratch_dir("recorder-state-first"));
  TrialRecorder rec(s, nullptr);
  record(rec, event(1, "t-s", payload::State{"triggered", false, "sim"}));
  record(rec, event(2, "t-s", payload::State{"reacting", false, "sim"}));
  payload::TrialStarted started;
  started.scenario = "dog_bark";
  started.source = "scenario";
  started.seed = 4;
  record(rec, event(3, "t-s", started));
  payload::SoundOnset heard;
  heard.sound.azimuth_deg = 33.0;
  record(rec, event(4, "t-s", heard));
  payload::SoundOnset ignored;
  ignored.sound.azimuth_deg = -90.0;
  ignored.ignored = true;
  ignored.reason = "a trial is running";
  record(rec, event(5, "t-s", ignored));
  auto t = s.trial("t-s");
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)["scenario"], "dog_bark");
  EXPECT_DOUBLE_EQ((*t)["azimuth_deg"].get<double>(), 33.0);
  EXPECT_EQ((*t)["events"].size(), 5u);
  store::TrialFilter f;
  f.scenario = "dog_bark";
  EXPECT_EQ(s.trials(f)["total"], 1);
}

// A child process writes complete trials as fast as it can and reports each committed one on a
// pipe; it is SIGKILLed in the middle of a later trial. Every reported trial must be intact.
TEST(Store, SurvivesKillDashNineDuringATrial) {
  const auto dir = test::scratch_dir("store-kill9");
  { Store init(dir); }  // create + migrate before forking
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    Store s(dir, false);
    for (int i = 0;; ++i) {
      const std::string id = "t-" + std::to_string(i);
      s.begin_trial(id, "", "kill9", i, {});
      for (int k = 0; k < 5; ++k) s.record_event(id, k, "stage", k, {{"k", k}, {"pad", std::string(200, 'x')}});
      s.add_media(id, "view0.jpg", "image", "image/jpeg", std::string(2000, static_cast<char>(i & 0x7f)));
      s.finish_trial(id, kDone, "", i + 0.5);
      const int n = i;
      if (::write(fds[1], &n, sizeof n) != sizeof n) ::_exit(1);
      s.begin_trial("t-open-" + std::to_string(i), "", "kill9", i, {});  // the one that will be cut
    }
  }
  ::close(fds[1]);
  int last = -1, n = 0;
  while (last < 40 && ::read(fds[0], &n, sizeof n) == sizeof n) last = n;
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  while (::read(fds[0], &n, sizeof n) == sizeof n) last = n;  // reported before the kill landed
  ::close(fds[0]);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_GE(last, 40);

  Store s(dir);
  EXPECT_EQ(s.integrity_check(), "ok");
  EXPECT_GE(s.interrupted_at_open(), 1);
  for (int i = 0; i <= last; ++i) {
    const std::string id = "t-" + std::to_string(i);
    auto t = s.trial(id);
    ASSERT_TRUE(t) << id;
    EXPECT_EQ((*t)["status"], "done") << id;
    EXPECT_EQ((*t)["events"].size(), 5u) << id;
    auto m = s.media(id, "view0.jpg");
    ASSERT_TRUE(m) << id;
    EXPECT_EQ(std::filesystem::file_size(m->path), 2000u) << id;
  }
}

}  // namespace
}  // namespace startle::store
