// Sorting recorded motion into fear classes: the rule recovers the synthesiser's class (whose
// keyframes encode each class independently of the rule), hand-built poses land where the rule
// says, onset alignment puts the reaction where asked; the labels file round-trips and refuses
// bad rows; weighted training holds out and seeds from the primary clips; and the real binary
// labels the MPI EBMDB clips and trains on them.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/fear_class_rule.hpp"
#include "models/motion/fear_labels.hpp"
#include "models/motion/motion_trainer.hpp"
#include "models/motion/reaction_onset.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace startle::motion {
namespace {

namespace fs = std::filesystem;

// A seated body at rest, hands in the lap, 30 fps; `pose(t)` moves the wrists (body frame
// offsets in metres: x = subject's left, y = up, z = forward) after `still_s`.
struct Pose {
  Eigen::Vector3d left, right;
};
MotionClip clip_moving_to(const Pose& target, double still_s, double move_s, double hold_s, const std::string& id = "c") {
  MotionClip c;
  c.id = id;
  c.fps = 30;
  c.subject = "test";
  const Eigen::Vector3d ls(0.18, -0.5, 0), rs(-0.18, -0.5, 0);  // MediaPipe: y down, z back
  const Pose rest{{0.12, -0.35, 0.25}, {-0.12, -0.35, 0.25}};
  const int n = static_cast<int>((still_s + move_s + hold_s) * c.fps) + 1;
  for (int i = 0; i < n; ++i) {
    const double t = i / c.fps;
    const double s = std::clamp((t - still_s) / move_s, 0.0, 1.0);
    const double a = s * s * (3 - 2 * s);
    auto to_mp = [&](const Eigen::Vector3d& body, const Eigen::Vector3d& mid) {
      return Eigen::Vector3d(mid.x() + body.x(), mid.y() - body.y(), mid.z() - body.z());
    };
    const Eigen::Vector3d mid = 0.5 * (ls + rs);
    kinematics::HumanArmFrame f;
    f.l_shoulder = ls;
    f.r_shoulder = rs;
    f.l_wrist = to_mp((1 - a) * rest.left + a * target.left, mid);
    f.r_wrist = to_mp((1 - a) * rest.right + a * target.right, mid);
    f.l_elbow = 0.5 * (f.l_shoulder + f.l_wrist) + Eigen::Vector3d(0.05, 0, 0);
    f.r_elbow = 0.5 * (f.r_shoulder + f.r_wrist) + Eigen::Vector3d(-0.05, 0, 0);
    c.frames.push_back(f);
  }
  return c;
}

TEST(FearClassRule, RecoversTheSynthesisersClassOnAnotherSeed) {
  SynthOptions o;
  o.seed = 11;  // neither of the seeds (1, 2) the thresholds were set on
  std::map<std::string, int> right, total;
  int all_right = 0;
  for (const auto& c : synthesise_dataset(synthesiser_classes(), o)) {
    ++total[c.fear_class];
    const bool ok = classify_fear_motion(c).fear_class == c.fear_class;
    right[c.fear_class] += ok;
    all_right += ok;
  }
  ASSERT_EQ(total.size(), 7u);
  for (const auto& [name, n] : total) {
    std::cout << "[ rule ] " << name << " " << right[name] << "/" << n << "\n";
    EXPECT_GE(right[name], n * 85 / 100) << name;
  }
  EXPECT_GE(all_right, 280 * 95 / 100);  // 271 of 280 when written
}

TEST(FearClassRule, HandBuiltPosesLandInTheirClass) {
  // Shoulder width 0.36 m: 0.36 × (body-frame units of the rule).
  const double w = 0.36;
  auto at = [&](double x, double u, double f) { return Eigen::Vector3d(x * w, u * w, f * w); };
  EXPECT_EQ(classify_fear_motion(clip_moving_to({at(0.5, 0.5, 0.2), at(-0.5, 0.5, 0.2)}, 0.5, 0.3, 1.0)).fear_class,
            "cover_head");
  EXPECT_EQ(classify_fear_motion(clip_moving_to({at(0.55, 0.0, 0.2), at(-0.55, 0.0, 0.2)}, 0.5, 0.3, 1.0)).fear_class,
            "cover_ears");
  EXPECT_EQ(classify_fear_motion(clip_moving_to({at(0.1, 0.0, 0.7), at(-0.1, 0.0, 0.7)}, 0.5, 0.3, 1.0)).fear_class,
            "hands_to_face");
  EXPECT_EQ(classify_fear_motion(clip_moving_to({at(0.1, -0.5, 0.5), at(-0.1, -0.5, 0.5)}, 0.5, 0.3, 1.0)).fear_class,
            "hands_to_chest");
  EXPECT_EQ(classify_fear_motion(clip_moving_to({at(1.5, 0.8, 0.7), at(-1.5, 0.8, 0.7)}, 0.5, 0.3, 1.0)).fear_class,
            "arms_flung_up");
  // One hand up to the mouth, the other stays in the lap; one arm out to the right side.
  const Eigen::Vector3d lap_r(-0.12, -0.35, 0.25), lap_l(0.12, -0.35, 0.25);
  EXPECT_EQ(classify_fear_motion(clip_moving_to({at(0.1, 0.0, 0.6), lap_r}, 0.5, 0.3, 1.0)).fear_class, "hand_to_mouth");
  const FearClassVerdict shield = classify_fear_motion(clip_moving_to({lap_l, at(-1.1, 0.1, 1.1)}, 0.5, 0.3, 1.0));
  EXPECT_EQ(shield.fear_class, "shield_sound_side");
  EXPECT_NEAR(shield.right_wrist.x(), -1.1, 0.05);  // the peak pose is the held pose
  EXPECT_NEAR(shield.right_wrist.y(), 0.1, 0.05);
  EXPECT_NEAR(shield.shoulder_width_m, 0.36, 1e-9);
  // A wrist that barely moves is no reaction; a high reach with one hand at the side is none.
  const FearClassVerdict still = classify_fear_motion(clip_moving_to({lap_l + Eigen::Vector3d(0.03, 0, 0), lap_r}, 0.5, 0.3, 1.0));
  EXPECT_EQ(still.fear_class, "");
  EXPECT_EQ(still.rule, "no wrist moved far enough");
}

TEST(FearClassRule, BadClipsAreRefused) {
  MotionClip one = clip_moving_to({{0, 0, 0}, {0, 0, 0}}, 0.1, 0.1, 0.1);
  one.frames.resize(1);
  EXPECT_THROW(classify_fear_motion(one), std::invalid_argument);
  MotionClip narrow = clip_moving_to({{0.1, 0, 0}, {-0.1, 0, 0}}, 0.1, 0.1, 0.1);
  for (auto& f : narrow.frames) f.r_shoulder = f.l_shoulder + Eigen::Vector3d(0.01, 0, 0);
  EXPECT_THROW(classify_fear_motion(narrow), std::invalid_argument);
}

TEST(ReactionOnset, FindsTheStartOfTheMovementAndRecutsToTheLead) {
  const Pose target{{0.1, 0.0, 0.25}, {-0.1, 0.0, 0.25}};
  const MotionClip late = clip_moving_to(target, 0.8, 0.4, 1.0);
  const double onset = reaction_onset_s(late);
  // Smoothstep speed 6s(1−s) reaches 20 % of its peak at s ≈ 0.053 of the 0.4 s rise (0.82 s);
  // the smoother (σ 50 ms) spreads the rise, moving it earlier by about one σ.
  EXPECT_GT(onset, 0.8 - 0.1);
  EXPECT_LT(onset, 0.8 + 0.05);
  const MotionClip cut = align_reaction_onset(late, 0.1);
  EXPECT_NEAR(reaction_onset_s(cut), 0.1, 1.0 / 30 + 1e-9);
  EXPECT_NEAR(cut.duration_s(), late.duration_s() - (onset - 0.1), 1.0 / 30 + 1e-9);
  EXPECT_EQ(cut.frames.back().l_wrist, late.frames.back().l_wrist);
  // A clip that moves at once gets held frames in front.
  const MotionClip early = clip_moving_to(target, 0.0, 0.4, 1.0);
  const MotionClip padded = align_reaction_onset(early, 0.3);
  EXPECT_GT(padded.frames.size(), early.frames.size());
  EXPECT_EQ(padded.frames.front().l_wrist, early.frames.front().l_wrist);
  EXPECT_NEAR(reaction_onset_s(padded), 0.3, 2.0 / 30 + 1e-9);
  EXPECT_THROW(align_reaction_onset(early, -0.1), std::invalid_argument);
}

std::vector<std::string> classes() { return synthesiser_classes(); }

TEST(FearLabels, RoundTripAndBadRows) {
  const fs::path dir = test::scratch_dir("fear-labels");
  FearLabelRow a{"clip_a", "AnBh", classify_fear_motion(clip_moving_to({{0.04, 0.0, 0.25}, {-0.04, 0.0, 0.25}}, 0.5, 0.3, 1.0))};
  FearLabelRow b{"clip, \"b\"", "DiMi", {}};
  write_fear_labels(dir / "labels.csv", {a, b});
  const auto labels = read_fear_labels(dir / "labels.csv", classes());
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(labels.at("clip_a"), a.verdict.fear_class);
  EXPECT_FALSE(a.verdict.fear_class.empty());
  EXPECT_EQ(labels.at("clip, \"b\""), "");

  auto expect_error = [&](const std::string& text, const std::string& says) {
    std::ofstream(dir / "bad.csv") << text;
    try {
      read_fear_labels(dir / "bad.csv", classes());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const MotionDataError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  expect_error("clip,fear_class\nx,cover_head\ny,scream\n", "bad.csv:3: unknown fear class 'scream'");
  expect_error("clip,fear_class\nx,cover_head\nx,cover_ears\n", "bad.csv:3: clip 'x' is listed twice");
  expect_error("clip,label\nx,cover_head\n", "bad.csv:1: needs the columns");
  expect_error("clip,fear_class\n\"x,cover_head\n", "bad.csv");

  MotionClip c = clip_moving_to({{0.1, 0, 0.2}, {-0.1, 0, 0.2}}, 0.1, 0.2, 0.3, "clip_a");
  MotionClip d = c;
  d.id = "clip, \"b\"";
  const auto kept = apply_fear_labels({c, d}, labels, "labels.csv");
  ASSERT_EQ(kept.size(), 1u);  // the unassigned clip is left out
  EXPECT_EQ(kept[0].fear_class, a.verdict.fear_class);
  d.id = "unlisted";
  EXPECT_THROW(apply_fear_labels({c, d}, labels, "labels.csv"), MotionDataError);
}

TEST(WeightedTraining, HoldsOutAndSeedsFromThePrimaryClips) {
  SynthOptions so;
  so.demos_per_class = 8;
  auto clips = synthesise_dataset({"cover_head"}, so);
  TrainOptions o;
  o.shape.hidden = 4;
  o.shape.mixtures = 2;
  o.max_epochs = 2;
  o.clip_weights.assign(clips.size(), 0.3);
  for (int i = 0; i < 5; ++i) o.clip_weights[static_cast<std::size_t>(i)] = 1.0;  // 5 primary clips
  TrainReport report;
  const MotionNetwork net = train_motion_network(clips, "cover_head", o, &report);
  std::set<std::string> primary;
  for (int i = 0; i < 5; ++i) primary.insert(clips[static_cast<std::size_t>(i)].id);
  ASSERT_EQ(report.validation_ids.size(), 1u);  // 0.2 × 5 primary
  EXPECT_TRUE(primary.count(report.validation_ids[0]));
  EXPECT_EQ(net.seed_windows.size(), 4u);  // the primary training clips only
  // Unweighted training is what it was: every clip is primary.
  o.clip_weights.clear();
  TrainReport plain;
  const MotionNetwork all = train_motion_network(clips, "cover_head", o, &plain);
  EXPECT_EQ(plain.validation_ids.size(), 2u);
  EXPECT_EQ(all.seed_windows.size(), 6u);
  o.clip_weights.assign(3, 1.0);
  EXPECT_THROW(train_motion_network(clips, "cover_head", o), std::invalid_argument);
  o.clip_weights.assign(clips.size(), 0.0);
  EXPECT_THROW(train_motion_network(clips, "cover_head", o), std::invalid_argument);
}

// ---- through the binary, on the real MPI EBMDB clips ----

fs::path mpi_dir() { return test::data_dir() / "motion" / "mpi_ebmdb"; }

TEST(LabelMotionCommand, LabelsTheRealClipsAndTrainingLearnsFromThem) {
  STARTLE_REQUIRE_PATH(mpi_dir() / "metadata.csv");
  const fs::path dir = test::scratch_dir("label-motion");
  auto imported = test::run_startle({"import", "motion", "--bvh", mpi_dir().string(), "--out", (dir / "clips").string(),
                                     "--label-from-metadata", (mpi_dir() / "metadata.csv").string(), "--drop-first-frame",
                                     "--json"});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  auto labelled = test::run_startle({"label", "motion", "--clips", (dir / "clips").string(), "--out",
                                     (dir / "labels.csv").string(), "--json"});
  ASSERT_EQ(labelled.exit_code, 0) << labelled.err;
  const auto j = labelled.last_json();
  std::cout << "[ label ] " << j.dump() << "\n";
  int assigned = 0;
  for (const auto& [name, n] : j.at("per_class").items()) assigned += n.get<int>();
  EXPECT_EQ(assigned + j.at("unassigned").get<int>(), 224);
  EXPECT_EQ(j.at("clips"), 224);
  EXPECT_GT(assigned, 0);
  // The file has one row per clip and its classes agree with the counts.
  const auto labels = read_fear_labels(dir / "labels.csv", classes());
  ASSERT_EQ(labels.size(), 224u);
  std::map<std::string, int> counted;
  for (const auto& [clip, name] : labels)
    if (!name.empty()) ++counted[name];
  for (const auto& [name, n] : j.at("per_class").items()) EXPECT_EQ(counted[name], n.get<int>()) << name;

  // Training a class on its recorded clips: they lead, the synthetic ones join at the weight.
  std::string best;
  int most = 0;
  for (const auto& [name, n] : j.at("per_class").items())
    if (n.get<int>() > most) most = n.get<int>(), best = name;
  ASSERT_GE(most, 3);
  auto synth = test::run_startle({"synth", "motion", "--out", (dir / "synth").string(), "--json"});
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  auto trained = test::run_startle({"train", "motion", "--data", (dir / "synth").string(), "--real",
                                    (dir / "clips").string(), "--labels", (dir / "labels.csv").string(), "--class", best,
                                    "--out", (dir / "nets").string(), "--epochs", "1", "--hidden", "8", "--mixtures", "2",
                                    "--synthetic-weight", "0.2", "--json"});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const auto t = trained.last_json().at("classes").at(best);
  EXPECT_EQ(t.at("synthetic_clips"), 40);
  EXPECT_EQ(t.at("synthetic_weight"), 0.2);
  EXPECT_GE(t.at("real_clips").get<int>(), 3);
  EXPECT_LE(t.at("real_clips").get<int>(), most);
  EXPECT_TRUE(fs::exists(dir / "nets" / (best + ".motion")));
  // A labels file naming an unknown class stops training before anything is written.
  std::ofstream(dir / "bad.csv") << "clip,fear_class\nx,scream\n";
  auto bad = test::run_startle({"train", "motion", "--data", (dir / "synth").string(), "--real", (dir / "clips").string(),
                                "--labels", (dir / "bad.csv").string(), "--all", "--out", (dir / "nets2").string()});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("bad.csv:2: unknown fear class 'scream'"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "nets2"));
}

}  // namespace
}  // namespace startle::motion
