// The trial's stages one at a time: admission, hearing (early and full clips), view merging and
// Eq. 2 in decide, and the once-only value that replaced a promise two threads could set.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "core/pipeline/admission.hpp"
#include "core/pipeline/decide_stage.hpp"
#include "core/pipeline/hear_stage.hpp"
#include "core/pipeline/look_stage.hpp"
#include "core/pipeline/once_value.hpp"
#include "tests/pipeline/small_collaborators.hpp"
#include "tests/support/test_env.hpp"

using namespace startle;
using namespace startle::pipeline;

TEST(OnceValue, TwoThreadsRacingToSetItSetItExactlyOnce) {
  // The failure it prevents: a promise set twice throws — on a worker thread, that terminates.
  std::promise<std::string> raw;
  raw.set_value("dog_bark");
  EXPECT_THROW(raw.set_value(""), std::future_error);

  for (int round = 0; round < 500; ++round) {
    OnceValue<std::string> v;
    std::atomic<bool> go{false};
    std::atomic<int> winners{0};
    std::string winner;
    std::mutex m;
    auto racer = [&](std::string value) {
      while (!go) std::this_thread::yield();
      if (v.set(value)) {
        ++winners;
        std::lock_guard l(m);
        winner = value;
      }
    };
    std::thread classifier(racer, "dog_bark"), abort_path(racer, "");
    go = true;
    classifier.join();
    abort_path.join();
    ASSERT_EQ(winners.load(), 1) << "round " << round;
    ASSERT_EQ(v.future().get(), winner);
  }
}

namespace {
struct AdmissionRig {
  double now = 10.0;
  int ids = 0;
  TrialAdmission a{AdmissionParams{3.0, false}, [this] { return now; }, [this] { return "t" + std::to_string(++ids); },
                   [] { return std::uint64_t{42}; }};
  LoudSound at(double t) {
    LoudSound s;
    s.t0_s = t;
    s.azimuth_deg = 30;
    return s;
  }
};
constexpr auto kNoWait = std::chrono::milliseconds(0);
}  // namespace

TEST(Admission, APlayedSoundStartsItsTrialOnlyWithAnOnsetAfterItWasPlayed) {
  AdmissionRig r;
  TrialRequest req;
  req.id = "scenario-1";
  req.source = "scenario";
  r.a.reserve(req);
  r.a.set_expect_after("scenario-1", 10.5);
  EXPECT_THROW(r.a.reserve(req), std::logic_error);  // one at a time
  EXPECT_FALSE(r.a.next(kNoWait));                     // not heard yet
  // An onset from before the sound was played belongs to something else.
  EXPECT_EQ(r.a.on_onset(r.at(10.2), true).outcome, OnsetDecision::Outcome::Ignored);
  EXPECT_EQ(r.a.on_onset(r.at(10.6), false).outcome, OnsetDecision::Outcome::Heard);  // even disarmed
  auto next = r.a.next(kNoWait);
  ASSERT_TRUE(next);
  EXPECT_TRUE(next->not_started.empty());
  EXPECT_EQ(next->request.id, "scenario-1");
  EXPECT_DOUBLE_EQ(next->request.onset->t0_s, 10.6);
  // While it runs, a room sound is ignored with the reason, and nothing else may be reserved.
  const auto during = r.a.on_onset(r.at(11), true);
  EXPECT_EQ(during.outcome, OnsetDecision::Outcome::Ignored);
  EXPECT_EQ(during.reason, "a trial is running");
  EXPECT_THROW(r.a.reserve(req), std::logic_error);
  r.a.trial_ended();
  EXPECT_FALSE(r.a.busy());
}

TEST(Admission, UnheardCancelledAndRoomSounds) {
  AdmissionRig r;
  TrialRequest req;
  req.id = "s";
  req.expect_after_s = 10.0;  // played at 10 s
  r.a.reserve(req);
  r.now = 12.9;
  EXPECT_FALSE(r.a.next(kNoWait));
  r.now = 13.1;  // onset_timeout_s (3 s) after it was played
  auto unheard = r.a.next(kNoWait);
  ASSERT_TRUE(unheard);
  EXPECT_EQ(unheard->not_started, "sound not detected");
  EXPECT_FALSE(r.a.busy());

  req.id = "s2";
  req.expect_after_s = r.now;
  r.a.reserve(req);
  r.a.cancel(Cancel::EmergencyStop, true);
  r.a.cancel(Cancel::OperatorStop, false);  // the first reason stays
  auto cancelled = r.a.next(kNoWait);
  ASSERT_TRUE(cancelled);
  EXPECT_EQ(cancelled->not_started, "emergency stop");

  EXPECT_EQ(r.a.on_onset(r.at(14), false).reason, "not armed");
  EXPECT_EQ(r.a.on_onset(r.at(14), true).outcome, OnsetDecision::Outcome::Started);
  EXPECT_EQ(r.a.on_onset(r.at(14.1), true).reason, "a trial is starting");
  auto room = r.a.next(kNoWait);
  ASSERT_TRUE(room);
  EXPECT_EQ(room->request.source, "room");
  EXPECT_EQ(room->request.seed, 42u);
}

TEST(Admission, QueueKeepsOneSoundForAfterTheTrial) {
  double now = 0;
  int ids = 0;
  TrialAdmission a(AdmissionParams{3.0, true}, [&] { return now; }, [&] { return "t" + std::to_string(++ids); },
                   [] { return std::uint64_t{1}; });
  LoudSound s;
  EXPECT_EQ(a.on_onset(s, true).outcome, OnsetDecision::Outcome::Started);
  ASSERT_TRUE(a.next(kNoWait));
  s.t0_s = 1;
  EXPECT_EQ(a.on_onset(s, true).outcome, OnsetDecision::Outcome::Queued);
  s.t0_s = 2;
  EXPECT_EQ(a.on_onset(s, true).outcome, OnsetDecision::Outcome::Ignored);  // only one waits
  EXPECT_FALSE(a.next(kNoWait));  // not while the trial runs
  a.trial_ended();
  auto queued = a.next(kNoWait);
  ASSERT_TRUE(queued);
  EXPECT_DOUBLE_EQ(queued->request.onset->t0_s, 1);
}

namespace {
ViewRecord view(int index, double body_yaw_deg, std::vector<DetectedObject> detections) {
  ViewRecord v;
  v.index = index;
  v.body_yaw_rad = body_yaw_deg * M_PI / 180;
  v.width = 640;
  v.height = 480;
  v.detections = std::move(detections);
  return v;
}
DetectedObject at_column(const std::string& object, float conf, double cx) {
  return {object.empty() ? "chair" : object, object, conf, cv::Rect2f(static_cast<float>(cx - 20), 200, 40, 40)};
}
fusion::SourceScorer scorer() {
  return fusion::SourceScorer(fusion::RelationTable::load(test::source_dir() / "config" / "relations.json"),
                              fusion::ScorerParams{0.05, 0.0});
}
}  // namespace

TEST(Look, BearingsAreTheCameraDirectionPlusThePinholeAngle) {
  auto v = view(0, 40, {at_column("dog", 0.9f, 320), at_column("dog", 0.9f, 0)});
  const auto b = detection_bearings_deg(v);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_NEAR(b[0], 40, 1e-9);
  // The left image edge is half the horizontal field of view to the left (+).
  EXPECT_NEAR(b[1], 40 + 60.9 / 2, 1e-9);
}

TEST(Decide, OneDogSeenInTwoViewsIsOneObservationAndTheSoundChoosesIt) {
  // The same dog at 40° and 41° in views centred at 40° and 55°; a person
  // 25° away; an unmapped chair that Table 1 knows nothing of.
  const double fx = 320 / std::tan(60.9 / 2 * M_PI / 180);
  std::vector<ViewRecord> views = {view(0, 40, {at_column("dog", 0.8f, 320), at_column("", 0.99f, 100)}),
                                   view(1, 55, {at_column("dog", 0.9f, 320 + fx * std::tan(14 * M_PI / 180))}),
                                   view(2, 25, {at_column("human", 0.9f, 320 - 0)})};
  for (auto& v : views) v.bearings_deg = detection_bearings_deg(v);
  ASSERT_NEAR(views[1].bearings_deg[0], 41, 1e-4);
  const Decision d = decide(scorer(), views, {"dog_bark", "female_scream"}, {0.9f, 0.1f}, 40, {45.45, 8});
  ASSERT_EQ(d.observations.size(), 2u);  // one dog (the more confident sighting), one person
  EXPECT_EQ(d.observations[0].object, "dog");
  EXPECT_EQ(d.observations[0].view, 1);
  EXPECT_FLOAT_EQ(static_cast<float>(d.observations[0].confidence), 0.9f);
  EXPECT_EQ(d.observations[1].object, "human");
  EXPECT_NEAR(d.observations[1].distance, 15 / 45.45, 1e-9);  // person at 25°, sound at 40°
  EXPECT_EQ(d.scores.verdict.label(), "dog");
  EXPECT_EQ(d.sentence, "I think it was the dog.");
  // The pair score is Eq. 2: p(sound) x confidence x (1 - distance).
  const auto& best = d.scores.pairs.front();
  EXPECT_NEAR(best.score, 0.9 * 0.9 * (1 - best.distance), 1e-6);

  // With no merging tolerance both sightings count.
  EXPECT_EQ(decide(scorer(), views, {"dog_bark", "female_scream"}, {0.9f, 0.1f}, 40, {45.45, 0}).observations.size(), 3u);
}

namespace {
// Answers from a script, one probability vector per call, and counts the calls.
class ScriptedClassifier : public SoundClassifierPort {
 public:
  explicit ScriptedClassifier(std::vector<std::vector<float>> answers) : answers_(std::move(answers)) {}
  const std::vector<std::string>& class_names() const override { return names_; }
  std::vector<float> classify(const audio::AudioClip&) const override { return answers_.at(calls_++); }
  int calls() const { return calls_; }

 private:
  std::vector<std::string> names_{"dog_bark", "door_knock"};
  std::vector<std::vector<float>> answers_;
  mutable int calls_ = 0;
};

struct HearRig {
  std::shared_ptr<robot::SimRobot> sim;
  std::unique_ptr<TrialContext> trial;
  std::unique_ptr<TrialGuard> guard;
  HearRig() {
    robot::SimRobotParams rp;
    rp.speech_dir = test::scratch_dir("hear-speech");
    sim = std::make_shared<robot::SimRobot>(rp, robot::SceneCameraSpec{}, test::flat_renderer());
    TrialRecord rec;
    rec.onset.t0_s = sim->now_s();
    trial = std::make_unique<TrialContext>(rec, 30);
    guard = std::make_unique<TrialGuard>(*sim, *trial);
  }
  HearingEvent clip(bool early, double seconds) {
    HearingEvent e;
    e.kind = HearingEvent::Kind::Clip;
    e.early = early;
    e.clip.sample_rate = 16000;
    e.clip.channels.assign(4, std::vector<float>(static_cast<std::size_t>(seconds * 16000), 0.1f));
    return e;
  }
};
}  // namespace

TEST(Hear, ASureEarlyClipDecidesWithoutWaitingForTheFullOne) {
  HearRig r;
  ScriptedClassifier c({{0.95f, 0.05f}});
  r.trial->add_clip(r.clip(true, 2.0));
  const auto h = hear(c, *r.guard, {1.0, {0.8, 2.0}});
  ASSERT_TRUE(h);
  EXPECT_TRUE(h->early);
  EXPECT_EQ(h->top_class(), "dog_bark");
  EXPECT_EQ(c.calls(), 1);
  EXPECT_NEAR(h->clip.clip.duration_s(), 2.0, 1e-9);
}

// Several decision points: an unsure first clip waits for the next early one, which decides when
// sure, without the full clip; a clip already overtaken by a longer one is not classified.
TEST(Hear, AnUnsureEarlyClipWaitsForTheNextEarlyOne) {
  HearRig r;
  ScriptedClassifier c({{0.6f, 0.4f}, {0.1f, 0.9f}});
  r.trial->add_clip(r.clip(true, 2.0));
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    r.trial->add_clip(r.clip(true, 2.5));
  });
  const auto h = hear(c, *r.guard, {5.0, {0.8, 2.0}});
  later.join();
  ASSERT_TRUE(h);
  EXPECT_TRUE(h->early);
  EXPECT_EQ(h->top_class(), "door_knock");  // the second early clip's answer
  EXPECT_EQ(h->clips_classified, 2);
  EXPECT_NEAR(h->clip.clip.duration_s(), 2.5, 1e-9);

  HearRig r2;
  ScriptedClassifier c2({{0.1f, 0.9f}});
  r2.trial->add_clip(r2.clip(true, 2.0));
  r2.trial->add_clip(r2.clip(true, 2.5));
  const auto h2 = hear(c2, *r2.guard, {5.0, {0.8, 2.0}});
  ASSERT_TRUE(h2);
  EXPECT_EQ(c2.calls(), 1);
  EXPECT_NEAR(h2->clip.clip.duration_s(), 2.5, 1e-9);
}

// Two moderately sure early clips that name the same class decide on the second; two that
// disagree, or one below the agreement bar, wait for more.
TEST(Hear, TwoEarlyClipsThatAgreeDecideWithoutTheFullOne) {
  const auto run = [](std::vector<std::vector<float>> answers) {
    HearRig r;
    ScriptedClassifier c(answers);
    r.trial->add_clip(r.clip(true, 2.0));
    std::thread later([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      r.trial->add_clip(r.clip(true, 2.5));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      r.trial->add_clip(r.clip(false, 3.5));
    });
    const auto h = hear(c, *r.guard, {5.0, {0.8, 0.6}});
    later.join();
    return h;
  };
  const auto agree = run({{0.65f, 0.35f}, {0.7f, 0.3f}, {0.1f, 0.9f}});
  ASSERT_TRUE(agree);
  EXPECT_TRUE(agree->early);
  EXPECT_EQ(agree->clips_classified, 2);
  EXPECT_EQ(agree->top_class(), "dog_bark");
  EXPECT_NEAR(agree->clip.clip.duration_s(), 2.5, 1e-9);

  const auto disagree = run({{0.65f, 0.35f}, {0.3f, 0.7f}, {0.1f, 0.9f}});
  ASSERT_TRUE(disagree);
  EXPECT_FALSE(disagree->early);
  EXPECT_EQ(disagree->clips_classified, 3);
  EXPECT_EQ(disagree->top_class(), "door_knock");

  const auto below = run({{0.55f, 0.45f}, {0.7f, 0.3f}, {0.1f, 0.9f}});  // the first is under 0.6
  ASSERT_TRUE(below);
  EXPECT_FALSE(below->early);
  EXPECT_EQ(below->clips_classified, 3);
}

TEST(EarlyDecision, OneSureClipOrTwoAgreeingOnesDecide) {
  const EarlyDecisionRule rule{0.8, 0.6};
  EXPECT_TRUE(early_clip_decides(rule, {0.1f, 0.85f, 0.05f}, {}));
  EXPECT_FALSE(early_clip_decides(rule, {0.1f, 0.7f, 0.2f}, {}));                  // alone, under 0.8
  EXPECT_TRUE(early_clip_decides(rule, {0.1f, 0.7f, 0.2f}, {0.2f, 0.6f, 0.2f}));   // agree, both >= 0.6
  EXPECT_FALSE(early_clip_decides(rule, {0.1f, 0.7f, 0.2f}, {0.2f, 0.59f, 0.21f}));  // the earlier one under 0.6
  EXPECT_FALSE(early_clip_decides(rule, {0.7f, 0.1f, 0.2f}, {0.2f, 0.7f, 0.1f}));  // both sure enough, of different classes
  EXPECT_FALSE(early_clip_decides({0.8, 2.0}, {0.1f, 0.79f, 0.11f}, {0.0f, 0.99f, 0.01f}));  // agreement off
  EXPECT_FALSE(early_clip_decides(rule, {}, {}));
  EXPECT_THROW(early_clip_decides(rule, {0.3f, 0.7f}, {0.2f, 0.7f, 0.1f}), std::invalid_argument);
  EXPECT_THROW(check_early_decision_rule({0.8, -0.1}), std::invalid_argument);
  EXPECT_THROW(check_early_decision_rule({std::nan(""), 0.6}), std::invalid_argument);
  EXPECT_NO_THROW(check_early_decision_rule({0.8, 0.6}));
}

TEST(Hear, AnUnsureEarlyClipWaitsForTheFullClip) {
  HearRig r;
  ScriptedClassifier c({{0.6f, 0.4f}, {0.1f, 0.9f}});
  r.trial->add_clip(r.clip(true, 2.0));
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    r.trial->add_clip(r.clip(false, 3.5));
  });
  const auto h = hear(c, *r.guard, {5.0, {0.8, 2.0}});
  later.join();
  ASSERT_TRUE(h);
  EXPECT_FALSE(h->early);
  EXPECT_EQ(h->top_class(), "door_knock");  // the full clip's answer
  EXPECT_EQ(h->clips_classified, 2);
  EXPECT_NEAR(h->clip.clip.duration_s(), 3.5, 1e-9);

  // The full clip never comes: the unsure early answer is used rather than none.
  HearRig r2;
  ScriptedClassifier c2({{0.6f, 0.4f}});
  r2.trial->add_clip(r2.clip(true, 2.0));
  const auto h2 = hear(c2, *r2.guard, {0.3, {0.8, 2.0}});
  ASSERT_TRUE(h2);
  EXPECT_TRUE(h2->early);
  EXPECT_EQ(h2->top_class(), "dog_bark");

  // No clip at all fails the trial with the reason; an abort ends the wait with nothing.
  HearRig r3;
  EXPECT_THROW(hear(c2, *r3.guard, {0.2, {0.8, 2.0}}), std::runtime_error);
  r3.trial->abort("operator stop");
  EXPECT_FALSE(hear(c2, *r3.guard, {5.0, {0.8, 2.0}}));
}
