#include "core/pipeline/fear_module.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "tests/pipeline/small_collaborators.hpp"
#include "tests/support/test_env.hpp"

using namespace startle;
using namespace startle::pipeline;

namespace {

std::filesystem::path board(const std::string& name, cv::Scalar colour) {
  const auto dir = test::scratch_dir("boards-" + name);
  cv::Mat img(200, 150, CV_8UC3, colour);
  const auto p = dir / (name + ".png");
  cv::imwrite(p.string(), img);
  return p;
}

struct Rig {
  EventBus bus;
  std::shared_ptr<robot::SimRobot> sim;
  test::EnergyHearing* hearing = nullptr;
  std::unique_ptr<FearModule> fm;
  std::mutex m;
  std::vector<TrialEvent> events;
  std::shared_ptr<EventBus::Subscription> sub;

  explicit Rig(std::vector<robot::SceneObjectSpec> objects, double hearing_azimuth, FearModuleParams params = {},
               std::function<std::shared_ptr<robot::Robot>(std::shared_ptr<robot::SimRobot>)> wrap = {},
               bool speech_blocks = false, std::shared_ptr<const SoundClassifierPort> classifier = nullptr) {
    robot::SimRobotParams rp;
    rp.speed = 2.0;
    rp.speech_blocks = speech_blocks;
    rp.speech_dir = test::scratch_dir("speech");
    robot::SceneCameraSpec scene;
    scene.objects = std::move(objects);
    sim = std::make_shared<robot::SimRobot>(rp, scene, test::flat_renderer());
    Collaborators c;
    auto h = std::make_unique<test::EnergyHearing>(hearing_azimuth);
    hearing = h.get();
    c.hearing = std::move(h);
    c.classifier = classifier ? classifier
                              : std::make_shared<test::ToneClassifier>(std::vector<std::string>{"dog_bark", "female_scream"},
                                                                       std::vector<double>{500, 1500});
    c.detector = std::make_shared<test::ColourDetector>();
    c.motion = std::make_shared<test::SweepMotion>();
    c.retarget = std::make_shared<test::LinearRetarget>();
    c.turn_planner = std::make_shared<test::ClampPlanner>();
    c.scorer = std::make_shared<fusion::SourceScorer>(
        fusion::RelationTable::load(test::source_dir() / "config" / "relations.json"), fusion::ScorerParams{0.05, 0.3});
    params.trial_timeout_s = 30;
    auto sim_ptr = sim;
    fm = std::make_unique<FearModule>(wrap ? wrap(sim) : std::shared_ptr<robot::Robot>(sim), std::move(c), params, bus,
                                      [sim_ptr](const SoundEmission& e, std::uint64_t seed) {
                                        robot::SoundPlacement p;
                                        p.azimuth_deg = e.azimuth_deg;
                                        p.distance_m = e.distance_m;
                                        p.seed = seed;
                                        return sim_ptr->emit_sound(e.mono, e.sample_rate, p, 0.1);
                                      });
    sub = bus.subscribe([this](const TrialEvent& e) {
      std::lock_guard l(m);
      events.push_back(e);
    }, 100000);
    fm->start();
  }
  ~Rig() {
    fm->shutdown();
    bus.flush();
  }
  std::vector<std::string> types(const std::string& trial) {
    bus.flush();
    std::lock_guard l(m);
    std::vector<std::string> out;
    for (const auto& e : events)
      if (e.trial_id == trial && e.type != event::kJoints && e.type != event::kState) out.push_back(e.type);
    return out;
  }
  std::vector<TrialEvent> of(const std::string& trial, const std::string& type) {
    bus.flush();
    std::lock_guard l(m);
    std::vector<TrialEvent> out;
    for (const auto& e : events)
      if (e.trial_id == trial && e.type == type) out.push_back(e);
    return out;
  }
};

robot::SceneObjectSpec object(const std::string& what, const std::filesystem::path& photo, double az, double dist = 2.0) {
  robot::SceneObjectSpec o;
  o.object = what;
  o.photo = photo;
  o.azimuth_deg = az;
  o.distance_m = dist;
  o.height_m = 0.6;
  return o;
}

SoundEmission sound(double freq, double az) {
  SoundEmission e;
  e.mono = test::tone(freq, 0.5);
  e.azimuth_deg = az;
  e.distance_m = 1.0;
  return e;
}

}  // namespace

TEST(FearModule, FullTrialFindsTheBarkingDog) {
  const auto red = board("red", {30, 30, 220}), blue = board("blue", {220, 30, 30});
  Rig rig({object("dog", red, 40), object("human", blue, -60)}, 40);
  const auto id = rig.fm->start_scenario("dog-test", sound(500, 40), 7, "dog");
  const auto rec = rig.fm->wait_for(id, 30);
  ASSERT_TRUE(rec) << "trial did not finish";
  ASSERT_EQ(rec->state, "done") << rec->abort_reason;
  ASSERT_TRUE(rec->verdict);
  EXPECT_EQ(rec->verdict->label(), "dog");
  EXPECT_EQ(rec->sentence, "I think it was the dog.");
  EXPECT_NEAR(rec->world_azimuth_deg, 40, 1e-9);
  ASSERT_EQ(rec->views.size(), 3u);
  // The views look at θ, θ-15, θ+15 and the dog is seen at ~40° in all of them.
  for (std::size_t v = 0; v < 3; ++v) {
    EXPECT_NEAR((rec->views[v].head_yaw_rad + rec->views[v].body_yaw_rad) * 180 / M_PI, rec->turn_plan.view_azimuths_deg[v], 0.5);
    ASSERT_FALSE(rec->views[v].detections.empty());
    EXPECT_NEAR(rec->views[v].bearings_deg[0], 40, 2.0);
  }
  // One dog after merging the three sightings; the person at -60° is outside every view.
  ASSERT_EQ(rec->observations.size(), 1u);
  ASSERT_FALSE(rec->pairs.empty());
  EXPECT_EQ(rec->pairs.front().sound, "dog_bark");
  EXPECT_EQ(rec->class_names.size(), 2u);
  EXPECT_GT(rec->ranked_classes().front().second, 0.9);
  ASSERT_TRUE(rec->joint_motion);
  ASSERT_TRUE(rec->human_motion);
  EXPECT_EQ(rec->human_motion->seed, 7u);
  EXPECT_TRUE(rec->fear_class == "flinch" || rec->fear_class == "cover");
  ASSERT_TRUE(rec->speech);
  EXPECT_GT(rec->speech->duration_s, 0.3);
  EXPECT_TRUE(std::filesystem::exists(rec->speech->wav));
  // Timings: every stage measured, in causal order.
  const auto& tm = rec->timings;
  EXPECT_GE(tm.onset_to_first_command_ms, 0);
  EXPECT_LE(tm.onset_to_first_command_ms, tm.onset_to_verdict_ms);
  EXPECT_GE(tm.onset_to_arm_command_ms, tm.onset_to_first_command_ms);
  EXPECT_EQ(tm.capture_ms.size(), 3u);
  EXPECT_EQ(tm.detection_ms.size(), 3u);
  EXPECT_GE(tm.classification_ms, 0);
  EXPECT_GT(tm.verdict_compute_ms, 0);
  EXPECT_GE(tm.total_ms, tm.onset_to_verdict_ms);

  // The event sequence the server and dashboard rely on.
  const auto types = rig.types(id);
  auto pos = [&](const std::string& t) { return std::find(types.begin(), types.end(), t) - types.begin(); };
  for (const char* t : {event::kTrialStarted, event::kLoudSound, event::kMotionPlanned, event::kFrame, event::kDetections,
                        event::kSoundClasses, event::kScores, event::kVerdict, event::kSpeech, event::kTimings, event::kTrialDone})
    EXPECT_NE(std::find(types.begin(), types.end(), t), types.end()) << t;
  EXPECT_LT(pos(event::kTrialStarted), pos(event::kFrame));
  EXPECT_LT(pos(event::kFrame), pos(event::kDetections));
  EXPECT_LT(pos(event::kScores), pos(event::kVerdict));
  EXPECT_LT(pos(event::kVerdict), pos(event::kSpeech));
  EXPECT_EQ(types.back(), event::kTrialDone);
  const auto frames = rig.of(id, event::kFrame);
  ASSERT_EQ(frames.size(), 3u);
  ASSERT_TRUE(frames[0].jpeg);
  EXPECT_FALSE(cv::imdecode(*frames[0].jpeg, cv::IMREAD_COLOR).empty());
  EXPECT_EQ(rig.of(id, event::kVerdict)[0].as<payload::Verdict>()->verdict.label(), "dog");
  const auto j = rec->to_json();
  EXPECT_EQ(j["verdict"], "dog");
  EXPECT_EQ(j["views"].size(), 3u);
}

TEST(FearModule, SourceOutOfViewIsNotInView) {
  // A bark from 40° while the only dog is behind the robot; the person in view cannot bark.
  const auto red = board("red", {30, 30, 220}), blue = board("blue", {220, 30, 30});
  Rig rig({object("dog", red, -150), object("human", blue, 45)}, 40);
  const auto id = rig.fm->start_scenario("hidden-dog", sound(500, 40), 3, "not in view");
  const auto rec = rig.fm->wait_for(id, 30);
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->state, "done") << rec->abort_reason;
  EXPECT_EQ(rec->verdict->label(), "not in view");
  EXPECT_EQ(rec->sentence, "I can't see what made that sound.");
  // Only the person is a candidate, through the unlikely scream class: far below the threshold.
  for (const auto& pair : rec->pairs) {
    EXPECT_EQ(pair.object, "human");
    EXPECT_LT(pair.score, 0.05);
  }
  EXPECT_EQ(rec->verdict->reason, "best score below threshold");
  EXPECT_FALSE(rec->observations.empty()) << rec->to_json()["views"].dump();  // the person was seen
}

// The first direction (the hearing's LoudSound) is 40° off; the refined one, 0.1 s later, is
// right: the turn is re-aimed before the pictures, so the views centre on the dog and find it.
// Within reaim_min_deg of the first, or with re-aiming off, the turn stays where it went.
TEST(FearModule, ARefinedDirectionReaimsTheTurnBeforeThePictures) {
  const auto red = board("red", {30, 30, 220}), blue = board("blue", {220, 30, 30});
  // A bark from 40°, heard first at `first_deg`, then (0.1 s later) at 40°.
  struct Run {
    std::unique_ptr<Rig> rig;
    std::string id;
    std::optional<TrialRecord> rec;
  };
  auto run = [&](double first_deg, double wait_s) {
    FearModuleParams p;
    p.reaim_wait_s = wait_s;
    p.reaim_min_deg = 10;
    Run r;
    r.rig = std::make_unique<Rig>(std::vector<robot::SceneObjectSpec>{object("dog", red, 40), object("human", blue, -90)}, first_deg, p);
    r.rig->hearing->set_refined_azimuth(40, 0.1);
    r.id = r.rig->fm->start_scenario("reaim", sound(500, 40), 7, "dog");
    r.rec = r.rig->fm->wait_for(r.id, 30);
    return r;
  };
  {
    const auto r = run(0, 0.5);
    ASSERT_TRUE(r.rec);
    const auto& rec = r.rec;
    ASSERT_EQ(rec->state, "done") << rec->abort_reason;
    ASSERT_TRUE(rec->reaimed_from_deg);
    EXPECT_NEAR(*rec->reaimed_from_deg, 0, 1e-9);
    EXPECT_NEAR(rec->world_azimuth_deg, 40, 1e-9);
    EXPECT_NEAR(rec->turn_plan.view_azimuths_deg[0], 40, 1.0);
    for (std::size_t v = 0; v < 3; ++v)
      EXPECT_NEAR((rec->views[v].head_yaw_rad + rec->views[v].body_yaw_rad) * 180 / M_PI, rec->turn_plan.view_azimuths_deg[v], 0.5);
    EXPECT_EQ(rec->verdict->label(), "dog");
    EXPECT_NEAR(rec->to_json()["reaimed_from_deg"].get<double>(), 0, 1e-9);
    // The stream says so (the dashboard's sound panel and the video draw the new direction).
    const auto published = r.rig->of(r.id, event::kSoundDirection);
    ASSERT_EQ(published.size(), 1u);
    const auto* d = published[0].as<payload::SoundDirection>();
    ASSERT_TRUE(d);
    EXPECT_NEAR(d->azimuth_deg, 40, 1e-9);
    EXPECT_NEAR(d->world_azimuth_deg, 40, 1e-9);
    EXPECT_NEAR(d->reaimed_from_deg, 0, 1e-9);
    EXPECT_GT(published[0].t, 0.09);  // after the refined direction came (0.1 s), before the pictures
    EXPECT_LT(published[0].t, r.rig->of(r.id, event::kFrame).at(0).t);
  }
  {
    const auto r = run(35, 0.5);  // 5° off: not worth a second turn
    ASSERT_TRUE(r.rec);
    ASSERT_EQ(r.rec->state, "done") << r.rec->abort_reason;
    EXPECT_FALSE(r.rec->reaimed_from_deg);
    EXPECT_NEAR(r.rec->world_azimuth_deg, 35, 1e-9);
    EXPECT_FALSE(r.rec->to_json().contains("reaimed_from_deg"));
    EXPECT_TRUE(r.rig->of(r.id, event::kSoundDirection).empty());
  }
  {
    const auto r = run(0, 0);  // re-aiming off
    ASSERT_TRUE(r.rec);
    ASSERT_EQ(r.rec->state, "done") << r.rec->abort_reason;
    EXPECT_FALSE(r.rec->reaimed_from_deg);
    EXPECT_NEAR(r.rec->world_azimuth_deg, 0, 1e-9);
    EXPECT_NEAR(r.rec->turn_plan.view_azimuths_deg[0], 0, 1.0);
  }
}

TEST(FearModule, DistanceDecidesBetweenTwoCandidates) {
  // A scream from -20°: two people, one at -22° and one at +8°; both in view, the near one wins.
  const auto blue = board("blue", {220, 30, 30});
  Rig rig({object("human", blue, -22), object("human", blue, 8)}, -20);
  const auto id = rig.fm->start_scenario("two-people", sound(1500, -20), 5, "human");
  const auto rec = rig.fm->wait_for(id, 30);
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->state, "done") << rec->abort_reason;
  EXPECT_EQ(rec->verdict->label(), "human");
  ASSERT_GE(rec->pairs.size(), 2u);
  const auto& best = rec->observations[static_cast<std::size_t>(rec->pairs.front().observation)];
  EXPECT_NEAR(best.bearing_deg, -22, 2.5);
  EXPECT_LT(rec->pairs.front().distance, rec->pairs.back().distance);
}

TEST(FearModule, OperatorStopAbortsAndTheNextTrialWorks) {
  const auto red = board("red", {30, 30, 220});
  Rig rig({object("dog", red, 30)}, 30);
  std::atomic<bool> stopped{false};
  auto sub = rig.bus.subscribe([&](const TrialEvent& e) {
    if (e.type == event::kFrame && !stopped.exchange(true)) rig.fm->stop();
  });
  const auto id = rig.fm->start_scenario("stop-me", sound(500, 30), 1);
  const auto rec = rig.fm->wait_for(id, 30);
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->state, "aborted");
  EXPECT_EQ(rec->abort_reason, "operator stop");
  EXPECT_EQ(rig.types(id).back(), event::kTrialAborted);
  rig.bus.unsubscribe(sub);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // let the first sound and its clip pass
  rig.sim->reset_pose();
  const auto id2 = rig.fm->start_scenario("again", sound(500, 30), 2, "dog");
  const auto rec2 = rig.fm->wait_for(id2, 30);
  ASSERT_TRUE(rec2);
  ASSERT_EQ(rec2->state, "done") << rec2->abort_reason;
  EXPECT_EQ(rec2->verdict->label(), "dog");
}

namespace {
// Stops the trial from inside classify(): the hearing then publishes the sound's class while the
// abort path publishes its empty one, at the same moment.
class StoppingClassifier : public test::ToneClassifier {
 public:
  StoppingClassifier() : ToneClassifier({"dog_bark", "female_scream"}, {500, 1500}) {}
  std::vector<float> classify(const audio::AudioClip& clip) const override {
    auto p = ToneClassifier::classify(clip);
    if (FearModule* fm = fm_.load()) fm->stop();
    return p;
  }
  std::atomic<FearModule*> fm_{nullptr};
};
}  // namespace

// Per-sound fear classes make the arms wait for the sound's class, which the hearing and the abort
// path both publish. Through a std::promise guarded by a plain bool this could set it twice and
// terminate the server; now the trial ends as stopped, every time.
TEST(FearModule, AStopWhileTheSoundIsClassifiedEndsTheTrialCleanly) {
  const auto red = board("red", {30, 30, 220});
  FearModuleParams params;
  params.fear_class.mode = FearClassPolicy::Mode::PerSound;
  params.fear_class.per_sound = {{"dog_bark", "cover"}};
  auto classifier = std::make_shared<StoppingClassifier>();
  Rig rig({object("dog", red, 30)}, 30, params, {}, false, classifier);
  classifier->fm_ = rig.fm.get();
  for (int round = 0; round < 4; ++round) {
    rig.sim->reset_pose();
    const auto id = rig.fm->start_scenario("stop-while-hearing", sound(500, 30), static_cast<std::uint64_t>(round));
    const auto rec = rig.fm->wait_for(id, 30);
    ASSERT_TRUE(rec) << "round " << round;
    EXPECT_EQ(rec->state, "aborted");
    EXPECT_EQ(rec->abort_reason, "operator stop");
    EXPECT_TRUE(rec->fear_class.empty() || rec->fear_class == "cover") << rec->fear_class;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the tone's clip and refractory time
  }
}

namespace {
// A robot whose camera fails after the first picture, like a bridge that went away.
class FlakyRobot : public robot::Robot {
 public:
  explicit FlakyRobot(std::shared_ptr<robot::SimRobot> s) : s_(std::move(s)) {}
  std::string kind() const override { return "flaky"; }
  bool connected() const override { return true; }
  double now_s() const override { return s_->now_s(); }
  void start_audio(robot::AudioCallback cb) override { s_->start_audio(std::move(cb)); }
  void stop_audio() override { s_->stop_audio(); }
  void turn(const robot::TurnTarget& t) override { s_->turn(t); }
  void play(const robot::JointTrajectory& t) override { s_->play(t); }
  bool wait(robot::MotionPart p, double timeout) override { return s_->wait(p, timeout); }
  robot::CameraImage capture() override {
    if (++captures_ > 1) throw robot::RobotError("camera connection reset");
    return s_->capture();
  }
  robot::Speech say(const std::string& t) override { return s_->say(t); }
  robot::JointState state() const override { return s_->state(); }
  void stop() override { s_->stop(); }

 private:
  std::shared_ptr<robot::SimRobot> s_;
  int captures_ = 0;
};
}  // namespace

TEST(FearModule, RobotFailureAbortsWithReason) {
  const auto red = board("red", {30, 30, 220});
  Rig rig({object("dog", red, 30)}, 30, {}, [](std::shared_ptr<robot::SimRobot> s) { return std::make_shared<FlakyRobot>(s); });
  const auto id = rig.fm->start_scenario("flaky", sound(500, 30), 11);
  const auto rec = rig.fm->wait_for(id, 30);
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->state, "aborted");
  EXPECT_EQ(rec->abort_reason, "robot lost: camera connection reset");
  EXPECT_EQ(rec->abort_stage, "capturing");
  const auto aborted = rig.of(id, event::kTrialAborted);
  ASSERT_EQ(aborted.size(), 1u);
  EXPECT_EQ(aborted[0].as<payload::TrialAborted>()->reason, "robot lost: camera connection reset");
}

TEST(FearModule, SoundDuringTrialIsLoggedNotStarted) {
  const auto red = board("red", {30, 30, 220});
  Rig rig({object("dog", red, 30)}, 30, {}, {}, /*speech_blocks=*/true);
  rig.fm->arm();
  std::atomic<bool> fired{false};
  // A second bang while NAO speaks (the first sound's clip is long done by then).
  auto sub = rig.bus.subscribe([&](const TrialEvent& e) {
    if (e.type == event::kVerdict && !fired.exchange(true)) rig.sim->emit_sound(test::tone(500, 0.3), 16000, {}, 0.6);
  });
  const auto id = rig.fm->start_scenario("busy", sound(500, 30), 4, "dog");
  const auto rec = rig.fm->wait_for(id, 30);
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->state, "done") << rec->abort_reason;
  rig.bus.flush();
  const auto logged = rig.of(id, event::kLoudSound);
  ASSERT_GE(logged.size(), 2u);
  EXPECT_FALSE(logged[0].as<payload::SoundOnset>()->ignored);
  EXPECT_TRUE(logged[1].as<payload::SoundOnset>()->ignored);
  rig.bus.unsubscribe(sub);
  // No second trial was started by it.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(rig.fm->last_record()->id, id);
}

TEST(FearModule, UnheardScenarioSoundAborts) {
  const auto red = board("red", {30, 30, 220});
  FearModuleParams p;
  p.scenario_onset_timeout_s = 0.5;
  Rig rig({object("dog", red, 30)}, 30, p);
  auto quiet = sound(500, 30);
  for (auto& v : quiet.mono) v *= 1e-4f;
  const auto id = rig.fm->start_scenario("quiet", quiet, 1);
  const auto rec = rig.fm->wait_for(id, 10);
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->state, "aborted");
  EXPECT_EQ(rec->abort_reason, "sound not detected");
  EXPECT_THROW(FearClassPolicy::Mode m = fear_class_mode_from_string("sometimes"); (void)m, std::invalid_argument);
}

TEST(FearModule, FixedAndPerSoundFearClasses) {
  const auto red = board("red", {30, 30, 220});
  Rig rig({object("dog", red, 30)}, 30);
  FearClassPolicy fixed;
  fixed.mode = FearClassPolicy::Mode::Fixed;
  fixed.fixed = "cover";
  EXPECT_THROW(rig.fm->set_fear_class_policy(FearClassPolicy{FearClassPolicy::Mode::Fixed, "nope", {}, ""}), std::invalid_argument);
  rig.fm->set_fear_class_policy(fixed);
  auto rec = rig.fm->wait_for(rig.fm->start_scenario("fixed", sound(500, 30), 1), 30);
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->fear_class, "cover");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  rig.sim->reset_pose();
  FearClassPolicy per;
  per.mode = FearClassPolicy::Mode::PerSound;
  per.per_sound = {{"dog_bark", "flinch"}};
  rig.fm->set_fear_class_policy(per);
  rec = rig.fm->wait_for(rig.fm->start_scenario("per-sound", sound(500, 30), 2), 30);
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->state, "done") << rec->abort_reason;
  EXPECT_EQ(rec->fear_class, "flinch");
}
