// The classifier two-sample test: chance on two samples of one distribution (Gaussian, and two
// halves of the real MPI EBMDB clips), near 1 on well-separated Gaussians and on real clips
// against held poses; the logistic regression's gradient against central finite differences;
// `startle eval motion --real DIR --json` through the real binary on a few imported BVH files.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include "core/study/csv_table.hpp"
#include "models/motion/bvh_import_dir.hpp"
#include "models/motion/c2st.hpp"
#include "models/motion/logistic_regression.hpp"
#include "models/motion/motion_features.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace startle::motion {
namespace {

namespace fs = std::filesystem;

Eigen::MatrixXd gaussian(int n, int d, double shift, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd m(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) m(i, j) = g(rng) + (j == 0 ? shift : 0.0);
  return m;
}

TEST(LogisticRegression, GradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const Eigen::MatrixXd x = gaussian(30, 4, 0.0, 3);
  Eigen::VectorXd t(30), s(30), theta(5);
  for (int i = 0; i < 30; ++i) {
    t(i) = u(rng) > 0 ? 1.0 : 0.0;
    s(i) = 0.5 + std::abs(u(rng));
  }
  for (int k = 0; k < 5; ++k) theta(k) = u(rng);
  const double l2 = 0.7, h = 1e-5;
  const Eigen::VectorXd g = logistic_gradient(x, t, s, l2, theta);
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd p = theta, m = theta;
    p(k) += h;
    m(k) -= h;
    const double fd = (logistic_objective(x, t, s, l2, p) - logistic_objective(x, t, s, l2, m)) / (2 * h);
    EXPECT_NEAR(g(k), fd, 1e-6 * (1 + std::abs(fd))) << "parameter " << k;
  }
}

TEST(LogisticRegression, FitReachesTheOptimum) {
  const Eigen::MatrixXd a = gaussian(40, 3, 0.0, 1), b = gaussian(40, 3, 1.0, 2);
  Eigen::MatrixXd x(80, 3);
  x << a, b;
  Eigen::VectorXd t(80), s = Eigen::VectorXd::Ones(80);
  t << Eigen::VectorXd::Zero(40), Eigen::VectorXd::Ones(40);
  const LogisticModel m = fit_logistic(x, t, s, 1.0);
  Eigen::VectorXd theta(4);
  theta << m.w, m.b;
  EXPECT_LT(logistic_gradient(x, t, s, 1.0, theta).norm(), 1e-8);
  EXPECT_GT(m.w(0), 0.3);  // B sits at larger x0
  // Perfectly separable data stays finite thanks to the penalty.
  Eigen::MatrixXd sep(4, 1);
  sep << -2, -1, 1, 2;
  Eigen::VectorXd st(4);
  st << 0, 0, 1, 1;
  const LogisticModel ms = fit_logistic(sep, st, Eigen::VectorXd::Ones(4), 0.1);
  EXPECT_TRUE(std::isfinite(ms.w(0)));
  EXPECT_GT(ms.probability(Eigen::VectorXd::Constant(1, 2.0)), 0.9);
  EXPECT_THROW(fit_logistic(sep, st, Eigen::VectorXd::Ones(4), 0.0), std::invalid_argument);
}

TEST(C2st, SameGaussianIsNearChance) {
  const Eigen::MatrixXd all = gaussian(240, 6, 0.0, 11);
  const C2stResult r = c2st(all.topRows(120), {}, all.bottomRows(120), {}, C2stOptions{});
  EXPECT_GE(r.accuracy, 0.40);
  EXPECT_LE(r.accuracy, 0.62);
  EXPECT_EQ(r.n_per_set, 120u);
  EXPECT_EQ(r.repeat_accuracies.size(), 5u);
}

TEST(C2st, SeparatedGaussiansAreToldApart) {
  // 5 standard deviations apart along one axis: the best possible accuracy is Φ(2.5) ≈ 0.994.
  const C2stResult r = c2st(gaussian(80, 6, 0.0, 21), {}, gaussian(150, 6, 5.0, 22), {}, C2stOptions{});
  EXPECT_GE(r.accuracy, 0.95);
  EXPECT_EQ(r.n_per_set, 80u);  // the larger set is subsampled
}

TEST(C2st, ActorsInBothSetsShareAFold) {
  // Both sets are the same six "actors", each far from the others: folds that split an actor's
  // rows of A from its rows of B would teach the classifier the actor, not the set.
  std::mt19937_64 rng(41);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd centre(6, 4);
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 4; ++j) centre(k, j) = 4.0 * g(rng);
  Eigen::MatrixXd a(60, 4), b(60, 4);
  std::vector<std::string> ga, gb;
  for (int i = 0; i < 60; ++i) {
    const int k = i % 6, m = (i * 7) % 6;  // different actor orders in the two sets
    for (int j = 0; j < 4; ++j) {
      a(i, j) = centre(k, j) + g(rng);
      b(i, j) = centre(m, j) + g(rng);
    }
    ga.push_back("actor" + std::to_string(k));
    gb.push_back("actor" + std::to_string(m));
  }
  const C2stResult r = c2st(a, ga, b, gb, C2stOptions{});
  EXPECT_GE(r.accuracy, 0.40);
  EXPECT_LE(r.accuracy, 0.62);
  // The failure this guards against: the same actors under other names in B are dealt to folds
  // apart from their A rows, and the test falls far below chance (0.11 with these seeds).
  for (auto& name : gb) name = "b_" + name;
  EXPECT_LT(c2st(a, ga, b, gb, C2stOptions{}).accuracy, 0.3);
}

TEST(C2st, DeterministicAndChecked) {
  const Eigen::MatrixXd a = gaussian(30, 3, 0.0, 31), b = gaussian(30, 3, 0.5, 32);
  std::vector<std::string> groups;
  for (int i = 0; i < 30; ++i) groups.push_back("p" + std::to_string(i % 6));
  C2stOptions o;
  o.seed = 9;
  EXPECT_EQ(c2st(a, groups, b, {}, o).repeat_accuracies, c2st(a, groups, b, {}, o).repeat_accuracies);
  EXPECT_THROW(c2st(a, std::vector<std::string>(30, "one"), b, {}, o), std::invalid_argument);  // one actor
  EXPECT_THROW(c2st(a, {}, gaussian(30, 2, 0.0, 1), {}, o), std::invalid_argument);             // widths
  EXPECT_THROW(c2st(a.topRows(1), {}, b, {}, o), std::invalid_argument);
  Eigen::MatrixXd bad = b;
  bad(3, 1) = std::nan("");
  EXPECT_THROW(c2st(a, {}, bad, {}, o), std::invalid_argument);
}

// ---- the real data set ----

fs::path mpi_dir() { return test::data_dir() / "motion" / "mpi_ebmdb"; }

// The 224 clips converted once for the tests below (a few seconds in the sanitizer build).
const std::vector<MotionClip>& real_clips() {
  static const std::vector<MotionClip> clips = [] {
    BvhDirOptions o;
    o.metadata = mpi_dir() / "metadata.csv";
    o.clip.drop_first_frame = true;
    return import_bvh_dir(mpi_dir(), o).clips;
  }();
  return clips;
}

TEST(C2stReal, TwoHalvesOfTheRealSetAreNearChance) {
  STARTLE_REQUIRE_PATH(mpi_dir() / "metadata.csv");
  const FeatureTable t = kinematic_feature_table(real_clips(), KinematicFeatureOptions{});
  ASSERT_GT(t.rows.rows(), 100);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(t.rows.rows()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::shuffle(order.begin(), order.end(), std::mt19937_64(5));
  const std::size_t half = order.size() / 2;
  Eigen::MatrixXd a(static_cast<Eigen::Index>(half), t.rows.cols()), b(static_cast<Eigen::Index>(order.size() - half), t.rows.cols());
  std::vector<std::string> ga, gb;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const auto row = t.rows.row(order[i]);
    const std::string& subject = t.subjects[static_cast<std::size_t>(order[i])];
    if (i < half) {
      a.row(static_cast<Eigen::Index>(i)) = row;
      ga.push_back(subject);
    } else {
      b.row(static_cast<Eigen::Index>(i - half)) = row;
      gb.push_back(subject);
    }
  }
  const C2stResult r = c2st(a, ga, b, gb, C2stOptions{});
  std::cout << "[ c2st ] real half vs real half: " << r.accuracy << " (" << r.n_per_set << " per set)\n";
  EXPECT_GE(r.accuracy, 0.40);
  EXPECT_LE(r.accuracy, 0.62);
}

TEST(C2stReal, RealVersusHeldPosesIsNearOne) {
  STARTLE_REQUIRE_PATH(mpi_dir() / "metadata.csv");
  // Each clip's own first pose held for the clip's length: real postures, no movement.
  std::vector<MotionClip> held = real_clips();
  for (auto& c : held) std::fill(c.frames.begin(), c.frames.end(), c.frames.front());
  KinematicFeatureOptions fo;
  const FeatureTable real = kinematic_feature_table(real_clips(), fo), still = kinematic_feature_table(held, fo);
  const C2stResult r = c2st(still.rows, {}, real.rows, real.subjects, C2stOptions{});
  std::cout << "[ c2st ] held pose vs real: " << r.accuracy << "\n";
  EXPECT_GE(r.accuracy, 0.95);
}

// ---- through the binary ----

TEST(EvalMotionReal, PrintsTheC2stReport) {
  const fs::path models = test::source_dir() / "models" / "motion";
  STARTLE_REQUIRE_PATH(mpi_dir() / "metadata.csv");
  STARTLE_REQUIRE_PATH(models / "cover_head.motion");
  // Four clips of ≥ 4 s per label from each of three actors, with their own metadata file.
  const study::CsvTable meta = study::read_csv(mpi_dir() / "metadata.csv");
  const auto col = [&](const char* name) { return *meta.column(name); };
  const auto dir = test::scratch_dir("eval-motion-real");
  std::ofstream csv(dir / "metadata.csv");
  csv << "file,label,actor\n";
  std::map<std::string, int> taken;
  for (const auto& row : meta.rows) {
    const std::string& actor = row[col("actor")];
    const std::string& label = row[col("label")];
    if (!std::set<std::string>{"AnBh", "DiMi", "LeSt"}.count(actor) || label == "Neutral") continue;
    if (std::stoi(row[col("n_frames")]) < 121 || taken[actor + label] == 2) continue;
    ++taken[actor + label];
    const fs::path file = row[col("file")];
    fs::create_directories(dir / "bvh" / file.parent_path());
    fs::copy_file(mpi_dir() / file, dir / "bvh" / file);
    csv << file.string() << "," << label << "," << actor << "\n";
  }
  csv.close();
  auto r = test::run_startle({"import", "motion", "--bvh", (dir / "bvh").string(), "--out", (dir / "clips").string(),
                              "--label-from-metadata", (dir / "metadata.csv").string(), "--drop-first-frame", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.last_json().at("clips"), 12);

  r = test::run_startle({"eval", "motion", "--models", models.string(), "--real", (dir / "clips").string(), "--samples", "2",
                         "--seed", "7", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  for (const char* key : {"c2st_accuracy", "c2st_accuracy_synthetic_baseline"}) {
    ASSERT_TRUE(j.contains(key)) << j.dump();
    EXPECT_GE(j[key].get<double>(), 0.0);
    EXPECT_LE(j[key].get<double>(), 1.0);
  }
  EXPECT_EQ(j.at("n_real").get<int>() + j.at("n_skipped").at("real").get<int>(), 12);
  EXPECT_EQ(j.at("n_generated").get<int>() + j.at("n_skipped").at("generated").get<int>(), 14);  // 2 × 7 classes
  EXPECT_EQ(j.at("n_synthetic").get<int>() + j.at("n_skipped").at("synthetic").get<int>(), 280);
  EXPECT_EQ(j.at("features").size(), kinematic_feature_names().size());
  EXPECT_TRUE(j.at("grouped_by_subject").get<bool>());
  for (const char* label : {"Fear", "Surprise"}) {
    ASSERT_TRUE(j.at("per_class").contains(label)) << j.dump();
    EXPECT_EQ(j["per_class"][label].at("compared_with"), "all");
    EXPECT_EQ(j["per_class"][label].at("n_real"), 6);
    EXPECT_TRUE(j["per_class"][label].contains("c2st_accuracy")) << j.dump();
  }
  // --real is its own report; --data belongs to the per-class scores.
  r = test::run_startle({"eval", "motion", "--real", (dir / "clips").string(), "--data", (dir / "clips").string()});
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace startle::motion
