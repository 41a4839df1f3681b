// Reproduces the paper's Table 3 (expert vs non-expert t-tests on Q1–Q10).
//
// The group sizes are not the 35 + 35 the text states: every expert mean is a multiple of 1/28
// (3.964 = 111/28, 3.893 = 109/28, 3.107 = 87/28) and every non-expert mean a multiple of 1/18
// (3.167 = 57/18, 4.056 = 73/18, 3.778 = 68/18), so n = 28 experts and 18 non-experts. The
// t-values then follow from Student's pooled t-test (df = 44) when the printed SDs are
// population SDs (n denominator, NumPy's default), not sample SDs.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/study/distributions.hpp"
#include "core/study/t_test.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace st = startle::study;

namespace {

struct Row {
  const char* item;
  double mean_expert, sd_expert, mean_non, sd_non, t, p;
};

// Table 3 as printed (Q2's expert mean 2.070 is 58/28 = 2.0714 misprinted).
const std::array<Row, 10> kTable3{{{"Q1", 3.357, 0.894, 3.167, 0.957, 0.67, 0.51},
                                   {"Q2", 2.070, 0.960, 2.222, 1.227, -0.45, 0.65},
                                   {"Q3", 4.571, 0.562, 4.056, 0.848, 2.42, 0.02},
                                   {"Q4", 3.964, 0.865, 3.333, 1.000, 2.21, 0.03},
                                   {"Q5", 3.893, 0.900, 3.556, 1.065, 1.13, 0.27},
                                   {"Q6", 2.75, 1.022, 3.222, 0.975, -1.52, 0.14},
                                   {"Q7", 3.75, 1.090, 3.278, 0.990, 1.45, 0.15},
                                   {"Q8", 3.107, 1.205, 2.278, 1.190, 2.236, 0.03},
                                   {"Q9", 3.107, 1.175, 3.778, 1.181, -1.84, 0.07},
                                   {"Q10", 3.250, 1.271, 2.667, 1.374, 1.44, 0.16}}};
constexpr std::size_t kExperts = 28, kNonExperts = 18;

// Published t-values have two decimals, some truncated rather than rounded (Q4: 2.2194 → 2.21),
// and the inputs themselves are rounded to three decimals.
constexpr double kTTolerance = 0.011;
constexpr double kPTolerance = 0.006;  // p printed with two decimals

st::SummaryStats from_table(double mean, double population_sd, std::size_t n) {
  return {mean, st::sample_sd_from_population_sd(population_sd, n), n};
}

// Counts c[0..4] of answers 1..5 with the given n, sum and sum of squares (first found).
std::optional<std::array<int, 5>> likert_counts(int n, int sum, int sum_sq) {
  for (int c1 = 0; c1 <= n; ++c1)
    for (int c2 = 0; c1 + c2 <= n; ++c2)
      for (int c3 = 0; c1 + c2 + c3 <= n; ++c3)
        for (int c4 = 0; c1 + c2 + c3 + c4 <= n; ++c4) {
          const int c5 = n - c1 - c2 - c3 - c4;
          if (c1 + 2 * c2 + 3 * c3 + 4 * c4 + 5 * c5 == sum && c1 + 4 * c2 + 9 * c3 + 16 * c4 + 25 * c5 == sum_sq)
            return std::array<int, 5>{c1, c2, c3, c4, c5};
        }
  return std::nullopt;
}

// Integer answers 1..5 for one group that have the table's mean and population SD: sum and
// sum of squares are integers, so rounding n·mean and n·(sd² + mean²) recovers them exactly.
std::vector<int> reconstruct_answers(double mean, double population_sd, std::size_t n) {
  const double nn = static_cast<double>(n);
  const double sum = nn * mean;
  EXPECT_NEAR(sum, std::round(sum), 0.05);  // the table's mean is consistent with this n
  const double exact_mean = std::round(sum) / nn;
  const double sum_sq = nn * (population_sd * population_sd + exact_mean * exact_mean);
  EXPECT_NEAR(sum_sq, std::round(sum_sq), 0.15);  // ... and its SD with integer answers
  auto counts = likert_counts(static_cast<int>(n), static_cast<int>(std::lround(sum)), static_cast<int>(std::lround(sum_sq)));
  EXPECT_TRUE(counts.has_value());
  std::vector<int> answers;
  if (!counts) return answers;
  for (int v = 1; v <= 5; ++v)
    for (int k = 0; k < (*counts)[v - 1]; ++k) answers.push_back(v);
  return answers;
}

}  // namespace

TEST(Table3, StudentTFromPrintedMeansAndPopulationSds) {
  for (const auto& r : kTable3) {
    const auto e = from_table(r.mean_expert, r.sd_expert, kExperts);
    const auto n = from_table(r.mean_non, r.sd_non, kNonExperts);
    const auto t = st::student_t_test(e, n);
    EXPECT_DOUBLE_EQ(t.df, 44);
    EXPECT_NEAR(t.t, r.t, kTTolerance) << r.item;
    EXPECT_NEAR(t.p, r.p, kPTolerance) << r.item;
    EXPECT_EQ(t.p < 0.05, r.p < 0.05) << r.item << ": significance differs";
  }
}

TEST(Table3, OtherReadingsDoNotReproduceIt) {
  // Sample-SD reading or Welch's test miss at least one printed t by more than 0.05 — which
  // is how the population-SD / Student reading above was singled out.
  double worst_sample_sd = 0, worst_welch = 0;
  for (const auto& r : kTable3) {
    const auto student_sample = st::student_t_test(st::SummaryStats{r.mean_expert, r.sd_expert, kExperts}, st::SummaryStats{r.mean_non, r.sd_non, kNonExperts});
    worst_sample_sd = std::max(worst_sample_sd, std::fabs(student_sample.t - r.t));
    const auto welch = st::welch_t_test(from_table(r.mean_expert, r.sd_expert, kExperts), from_table(r.mean_non, r.sd_non, kNonExperts));
    worst_welch = std::max(worst_welch, std::fabs(welch.t - r.t));
  }
  EXPECT_GT(worst_sample_sd, 0.05);
  EXPECT_GT(worst_welch, 0.05);
}

TEST(Table3, AnalyzeCommandOnReconstructedAnswers) {
  // A CSV of integer answers with exactly the table's per-group sums and sums of squares;
  // `startle analyze` must then print the table's means, SDs, t and p.
  std::vector<std::vector<int>> expert(kTable3.size()), non(kTable3.size());
  for (std::size_t i = 0; i < kTable3.size(); ++i) {
    expert[i] = reconstruct_answers(kTable3[i].mean_expert, kTable3[i].sd_expert, kExperts);
    non[i] = reconstruct_answers(kTable3[i].mean_non, kTable3[i].sd_non, kNonExperts);
    ASSERT_EQ(expert[i].size(), kExperts);
    ASSERT_EQ(non[i].size(), kNonExperts);
  }
  const auto csv = startle::test::scratch_dir("table3") / "table3_reconstructed.csv";
  {
    std::ofstream out(csv);
    out << "participant,group";
    for (const auto& r : kTable3) out << "," << r.item;
    out << "\n";
    for (std::size_t p = 0; p < kExperts + kNonExperts; ++p) {
      const bool is_expert = p < kExperts;
      out << "p" << p + 1 << "," << (is_expert ? "expert" : "non-expert");
      for (std::size_t i = 0; i < kTable3.size(); ++i) out << "," << (is_expert ? expert[i][p] : non[i][p - kExperts]);
      out << "\n";
    }
  }
  // The committed copy (for `startle analyze` by hand, see core/study/README.md) is this file.
  {
    std::ifstream generated(csv), committed(startle::test::source_dir() / "tests/study/data/table3_reconstructed.csv");
    std::stringstream g, c;
    g << generated.rdbuf();
    c << committed.rdbuf();
    EXPECT_EQ(g.str(), c.str()) << "tests/study/data/table3_reconstructed.csv is out of date";
  }
  auto result = startle::test::run_startle({"analyze", "--csv", csv.string(), "--group", "group", "--json"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const auto j = result.last_json();
  ASSERT_EQ(j["items"].size(), kTable3.size());  // `participant` is skipped as an id column
  for (const auto& r : kTable3) {
    const auto& item = j["items"][r.item];
    const auto& e = item["groups"]["expert"];
    const auto& n = item["groups"]["non-expert"];
    EXPECT_EQ(e["n"], kExperts);
    EXPECT_EQ(n["n"], kNonExperts);
    EXPECT_NEAR(e["mean"].get<double>(), r.mean_expert, 0.0015) << r.item;  // 0.0015: Q2's misprint
    EXPECT_NEAR(n["mean"].get<double>(), r.mean_non, 0.0005) << r.item;
    auto population_sd = [](double sd, std::size_t size) { return sd * std::sqrt((size - 1.0) / size); };
    // Integer answers cannot hit every printed SD exactly (Q8 non-experts: 1.190 printed, the
    // nearest achievable with n = 18 and sum 41 is 1.1928).
    EXPECT_NEAR(population_sd(e["sd"].get<double>(), kExperts), r.sd_expert, 0.003) << r.item;
    EXPECT_NEAR(population_sd(n["sd"].get<double>(), kNonExperts), r.sd_non, 0.003) << r.item;
    EXPECT_NEAR(item["student"]["t"].get<double>(), r.t, 0.01) << r.item;
    EXPECT_DOUBLE_EQ(item["student"]["df"].get<double>(), 44);
    EXPECT_NEAR(item["student"]["p"].get<double>(), r.p, kPTolerance) << r.item;
    for (const char* key : {"welch", "mann_whitney"}) EXPECT_TRUE(item.contains(key));
    EXPECT_TRUE(item["cohen_d"].is_number());
  }
}
