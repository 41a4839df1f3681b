// MotionGenerator: load/sample contract, determinism, bad weight files, a tiny training run,
// and the shipped networks (if present).
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "models/common/tensor_archive.hpp"
#include "models/motion/arm_features.hpp"
#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/motion_generator.hpp"
#include "models/motion/motion_trainer.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace startle::motion {
namespace {

namespace fs = std::filesystem;

std::vector<MotionClip> tiny_set(const std::string& name, int demos) {
  SynthOptions o;
  o.demos_per_class = demos;
  return synthesise_dataset({name}, o);
}

TrainOptions tiny_options(int epochs) {
  TrainOptions o;
  o.shape.hidden = 6;
  o.shape.mixtures = 2;
  o.max_epochs = epochs;
  o.patience = epochs;
  o.batch = 32;
  return o;
}

// One tiny trained network shared by the tests below (training it once keeps the area fast).
const fs::path& tiny_models_dir() {
  static const fs::path dir = [] {
    const fs::path d = test::scratch_dir("motion-tiny-models");
    const MotionNetwork net = train_motion_network(tiny_set("cover_head", 5), "cover_head", tiny_options(2));
    save_motion_network(net, motion_network_file(d, "cover_head"));
    return d;
  }();
  return dir;
}

TEST(MotionTrainer, TrainingLowersTheLoss) {
  std::vector<EpochReport> epochs;
  TrainReport report;
  train_motion_network(tiny_set("hands_to_chest", 4), "hands_to_chest", tiny_options(4), &report,
                       [&](const EpochReport& e) { epochs.push_back(e); });
  ASSERT_EQ(epochs.size(), 4u);
  EXPECT_LT(epochs.back().train_nll, epochs.front().train_nll);
  EXPECT_EQ(report.validation_ids.size(), 1u);
  EXPECT_GT(report.train_windows, 100u);
  EXPECT_THROW(train_motion_network(tiny_set("hands_to_chest", 4), "cover_head", tiny_options(1)), std::invalid_argument);
  EXPECT_THROW(train_motion_network(tiny_set("hands_to_chest", 2), "hands_to_chest", tiny_options(1)), std::invalid_argument);
}

TEST(MotionGenerator, SameSeedSameMotionDifferentSeedDifferentMotion) {
  const auto gen = MotionGenerator::load(tiny_models_dir());
  ASSERT_EQ(gen.fear_classes(), std::vector<std::string>{"cover_head"});
  SampleOptions o;
  o.max_seconds = 3;
  const MotionSample a = gen.sample("cover_head", 11, o), b = gen.sample("cover_head", 11, o);
  const MotionSample c = gen.sample("cover_head", 12, o);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  ASSERT_GT(a.frames.size(), 20u);
  EXPECT_DOUBLE_EQ(a.fps, 50.0);
  EXPECT_EQ(a.seed, 11u);
  for (std::size_t i = 0; i < a.frames.size(); ++i) EXPECT_EQ(a.frames[i].r_wrist, b.frames[i].r_wrist);
  const std::size_t n = std::min(a.frames.size(), c.frames.size());
  double diff = 0;
  for (std::size_t i = 0; i < n; ++i) diff += (a.frames[i].r_wrist - c.frames[i].r_wrist).norm();
  EXPECT_TRUE(a.frames.size() != c.frames.size() || diff > 1e-6);
  // Shoulders fixed, bone lengths constant after post-processing.
  const double upper = (a.frames[0].l_elbow - a.frames[0].l_shoulder).norm();
  for (const auto& f : a.frames) {
    EXPECT_EQ(f.l_shoulder, a.frames[0].l_shoulder);
    EXPECT_NEAR((f.l_elbow - f.l_shoulder).norm(), upper, 1e-9);
    EXPECT_NEAR((f.r_elbow - f.r_shoulder).norm(), upper, 1e-9);
  }
  EXPECT_THROW(gen.sample("nope", 1), std::invalid_argument);
  SampleOptions rest = o;
  rest.seed_from_rest = true;
  EXPECT_GT(gen.sample("cover_head", 3, rest).frames.size(), 1u);
}

TEST(MotionGenerator, BadWeightFilesGiveClearErrors) {
  const fs::path dir = test::scratch_dir("motion-bad-weights");
  EXPECT_THROW(MotionGenerator::load(dir / "missing"), models::ModelFileError);
  EXPECT_THROW(MotionGenerator::load(dir), models::ModelFileError);  // empty folder
  const fs::path good = motion_network_file(tiny_models_dir(), "cover_head");
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir / "cut.motion", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_THROW(MotionGenerator::load(dir), models::ModelFileError);
  fs::remove(dir / "cut.motion");
  // A well-formed archive with the wrong theta size, and one with a NaN weight.
  models::TensorArchive a = models::load_tensor_archive(good);
  a.put("theta", {3}, {1, 2, 3});
  models::save_tensor_archive(a, dir / "shape.motion");
  EXPECT_THROW(MotionGenerator::load(dir), models::ModelFileError);
  fs::remove(dir / "shape.motion");
  a = models::load_tensor_archive(good);
  a.tensors["theta"].values[5] = std::nanf("");
  models::save_tensor_archive(a, dir / "nan.motion");
  EXPECT_THROW(MotionGenerator::load(dir), models::ModelFileError);
  fs::remove(dir / "nan.motion");
  a = models::load_tensor_archive(good);
  a.metadata["hidden"] = 1 << 20;  // absurd size from a header value: rejected before allocating
  models::save_tensor_archive(a, dir / "huge.motion");
  EXPECT_THROW(MotionGenerator::load(dir), models::ModelFileError);
}

TEST(MotionGenerator, ShippedNetworksSampleEveryClass) {
  const fs::path dir = test::source_dir() / "models" / "motion";
  bool any = false;
  for (const auto& e : fs::directory_iterator(dir)) any = any || e.path().extension() == ".motion";
  if (!any) GTEST_SKIP() << "no shipped *.motion networks in " << dir;
  const auto gen = MotionGenerator::load(dir);
  EXPECT_EQ(gen.fear_classes().size(), 7u);
  for (const auto& name : gen.fear_classes()) {
    const MotionSample s = gen.sample(name, 1);
    EXPECT_GT(s.frames.size(), 50u) << name;  // at least a second at 50 fps
    for (const auto& f : s.frames) ASSERT_TRUE(f.r_wrist.allFinite() && f.l_wrist.allFinite()) << name;
  }
}

TEST(MotionCommands, UsageErrorsExitTwo) {
  const fs::path data = test::scratch_dir("motion-cli-data");
  const auto r = test::run_startle({"train", "motion", "--data", data.string(), "--out", data.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const auto r2 = test::run_startle({"train", "motion", "--data", data.string(), "--out", data.string(), "--all",
                                     "--class", "cover_head"});
  EXPECT_EQ(r2.exit_code, 2) << r2.err;
  const auto r3 = test::run_startle({"eval", "motion", "--models", data.string(), "--json"});
  EXPECT_EQ(r3.exit_code, 1);
  EXPECT_NE(r3.err.find("no *.motion"), std::string::npos) << r3.err;
}

TEST(MotionCommands, SynthTrainEvalEndToEnd) {
  const fs::path dir = test::scratch_dir("motion-cli-e2e");
  auto r = test::run_startle({"synth", "motion", "--out", (dir / "data").string(), "--class", "cover_ears", "--demos",
                              "4", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.last_json()["clips"], 4);
  r = test::run_startle({"train", "motion", "--data", (dir / "data").string(), "--class", "cover_ears", "--out",
                         (dir / "m").string(), "--epochs", "1", "--hidden", "4", "--mixtures", "2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "m" / "cover_ears.motion"));
  r = test::run_startle({"eval", "motion", "--models", (dir / "m").string(), "--data", (dir / "data").string(),
                         "--samples", "3", "--plots", (dir / "plots").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json()["classes"]["cover_ears"];
  for (const char* key : {"nll", "progress_error", "realism_ratio", "diversity_ratio", "identical_pairs"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.size(), 5u);
  EXPECT_TRUE(fs::exists(dir / "plots" / "motion_cover_ears.png"));
}

}  // namespace
}  // namespace startle::motion
