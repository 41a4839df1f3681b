// Study statistics checked against independent computations: closed forms and Simpson
// integration of the t and normal densities, binomial sums for the incomplete beta, brute-force
// enumeration for the exact Mann–Whitney distribution, and published R results for the classic
// `sleep` data set (Student 1908 / Cushny & Peebles).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/study/descriptives.hpp"
#include "core/study/distributions.hpp"
#include "core/study/mann_whitney.hpp"
#include "core/study/reliability.hpp"
#include "core/study/t_test.hpp"

namespace st = startle::study;

namespace {

double t_density(double x, double df) {
  const double c = std::exp(std::lgamma((df + 1) / 2) - std::lgamma(df / 2)) / std::sqrt(df * std::numbers::pi);
  return c * std::pow(1 + x * x / df, -(df + 1) / 2);
}

// 1 − 2∫_0^|t| f: composite Simpson, independent of the incomplete beta.
double t_p_by_integration(double t, double df) {
  const int n = 20000;
  const double b = std::fabs(t), h = b / n;
  double s = t_density(0, df) + t_density(b, df);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * t_density(i * h, df);
  return 1.0 - 2.0 * s * h / 3.0;
}

double normal_p_by_integration(double z) {
  const int n = 20000;
  const double b = std::fabs(z), h = b / n;
  auto f = [](double x) { return std::exp(-x * x / 2) / std::sqrt(2 * std::numbers::pi); };
  double s = f(0) + f(b);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * f(i * h);
  return 1.0 - 2.0 * s * h / 3.0;
}

double binomial_upper_tail(int n, int k, double p) {  // P(Bin(n, p) >= k)
  double s = 0;
  for (int j = k; j <= n; ++j)
    s += std::exp(std::lgamma(n + 1.0) - std::lgamma(j + 1.0) - std::lgamma(n - j + 1.0)) * std::pow(p, j) *
         std::pow(1 - p, n - j);
  return s;
}

const std::vector<double> kSleep1{0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0};
const std::vector<double> kSleep2{1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4};

}  // namespace

TEST(IncompleteBeta, MatchesClosedFormsAndBinomialSums) {
  for (double x : {0.01, 0.2, 0.5, 0.77, 0.99}) {
    EXPECT_NEAR(st::regularized_incomplete_beta(3.5, 1, x), std::pow(x, 3.5), 1e-13);
    EXPECT_NEAR(st::regularized_incomplete_beta(1, 2.5, x), 1 - std::pow(1 - x, 2.5), 1e-13);
    // I_p(k, n−k+1) = P(Bin(n, p) >= k)
    for (int k : {1, 4, 9}) EXPECT_NEAR(st::regularized_incomplete_beta(k, 12 - k + 1, x), binomial_upper_tail(12, k, x), 1e-12);
  }
  EXPECT_NEAR(st::regularized_incomplete_beta(0.5, 0.5, 0.25), 2 / std::numbers::pi * std::asin(0.5), 1e-13);
  EXPECT_EQ(st::regularized_incomplete_beta(2, 3, 0), 0.0);
  EXPECT_EQ(st::regularized_incomplete_beta(2, 3, 1), 1.0);
  EXPECT_THROW(st::regularized_incomplete_beta(-1, 3, 0.5), std::domain_error);
  EXPECT_THROW(st::regularized_incomplete_beta(1, 3, 1.5), std::domain_error);
}

TEST(TDistribution, ClosedFormsForOneAndTwoDegreesOfFreedom) {
  for (double t : {0.1, 0.7, 1.5, 3.0, 12.0, 150.0}) {
    EXPECT_NEAR(st::student_t_two_sided_p(t, 1), 1 - 2 / std::numbers::pi * std::atan(t), 1e-12);
    EXPECT_NEAR(st::student_t_two_sided_p(-t, 2), 1 - t / std::sqrt(2 + t * t), 1e-12);
  }
}

TEST(TDistribution, MatchesNumericalIntegrationOfTheDensity) {
  for (double df : {1.0, 2.5, 5.0, 17.776, 44.0, 120.0})
    for (double t : {0.05, 0.67, 1.0, 1.8608, 2.42, 4.0}) {
      EXPECT_NEAR(st::student_t_two_sided_p(t, df), t_p_by_integration(t, df), 1e-8) << "t=" << t << " df=" << df;
      EXPECT_NEAR(st::student_t_cdf(-t, df), t_p_by_integration(t, df) / 2, 1e-8);
      EXPECT_NEAR(st::student_t_cdf(t, df), 1 - t_p_by_integration(t, df) / 2, 1e-8);
    }
}

TEST(TDistribution, ReproducesPrintedCriticalValues) {
  // Two-sided critical values from standard t tables (6–7 significant digits).
  EXPECT_NEAR(st::student_t_two_sided_p(2.228139, 10), 0.05, 1e-6);
  EXPECT_NEAR(st::student_t_two_sided_p(2.042272, 30), 0.05, 1e-6);
  EXPECT_NEAR(st::student_t_two_sided_p(2.845340, 20), 0.01, 1e-6);
  EXPECT_NEAR(st::student_t_two_sided_p(2.015048, 5), 0.10, 1e-6);
  EXPECT_NEAR(st::student_t_two_sided_p(12.70620, 1), 0.05, 1e-6);
  EXPECT_DOUBLE_EQ(st::student_t_two_sided_p(0, 7), 1.0);
  EXPECT_TRUE(std::isnan(st::student_t_two_sided_p(NAN, 7)));
  EXPECT_THROW(st::student_t_two_sided_p(1, 0), std::domain_error);
  // Large df tends to the normal.
  EXPECT_NEAR(st::student_t_two_sided_p(1.959964, 1e9), 0.05, 1e-6);
}

TEST(NormalDistribution, MatchesIntegrationAndTables) {
  for (double z : {0.3, 1.0, 1.959964, 2.575829, 3.5}) EXPECT_NEAR(st::normal_two_sided_p(z), normal_p_by_integration(z), 1e-10);
  EXPECT_NEAR(st::normal_two_sided_p(1.959964), 0.05, 1e-6);
  EXPECT_NEAR(st::normal_two_sided_p(-2.575829), 0.01, 1e-6);
  EXPECT_NEAR(st::normal_cdf(1.644854), 0.95, 1e-6);
}

TEST(Descriptives, QuartilesAndSpread) {
  std::vector<double> x{7, 1, 3, 10, 2, 5, 4, 9, 6, 8};  // 1..10 shuffled
  auto d = st::describe(x);
  EXPECT_EQ(d.n, 10u);
  EXPECT_DOUBLE_EQ(d.mean, 5.5);
  EXPECT_NEAR(d.sd, std::sqrt(82.5 / 9.0), 1e-12);  // Σ(x−5.5)² = 82.5
  EXPECT_DOUBLE_EQ(d.median, 5.5);
  EXPECT_DOUBLE_EQ(d.q1, 3.25);  // R: quantile(1:10, 0.25)
  EXPECT_DOUBLE_EQ(d.q3, 7.75);
  EXPECT_DOUBLE_EQ(d.iqr, 4.5);
  auto one = st::describe({4});
  EXPECT_EQ(one.median, 4);
  EXPECT_TRUE(std::isnan(one.sd));
  EXPECT_TRUE(std::isnan(st::describe({}).mean));
  // Large offset: two-pass variance keeps precision.
  EXPECT_NEAR(st::describe({1e9 + 1, 1e9 + 2, 1e9 + 3}).sd, 1.0, 1e-9);
}

TEST(TTest, SleepDataMatchesR) {
  // R: t.test(extra ~ group, data = sleep, var.equal = TRUE) → t = -1.8608, df = 18, p = 0.07919
  //    t.test(extra ~ group, data = sleep)                  → t = -1.8608, df = 17.776, p = 0.07939
  auto s = st::student_t_test(kSleep1, kSleep2);
  EXPECT_NEAR(s.t, -1.8608, 5e-5);
  EXPECT_DOUBLE_EQ(s.df, 18);
  EXPECT_NEAR(s.p, 0.07919, 5e-6);
  auto w = st::welch_t_test(kSleep1, kSleep2);
  EXPECT_NEAR(w.t, -1.8608, 5e-5);
  EXPECT_NEAR(w.df, 17.776, 5e-4);
  EXPECT_NEAR(w.p, 0.07939, 5e-6);
  EXPECT_NEAR(s.p, t_p_by_integration(s.t, s.df), 1e-8);
  EXPECT_NEAR(w.p, t_p_by_integration(w.t, w.df), 1e-8);
}

TEST(TTest, IndependentFormulaOnUnequalGroups) {
  std::vector<double> a{3, 4, 4, 5, 5, 5, 2, 4}, b{2, 3, 1, 2, 4, 3, 2, 1, 3, 2, 5, 1};
  // Sums-of-squares form, written independently of the implementation.
  auto ss = [](const std::vector<double>& x) {
    double s = 0, s2 = 0;
    for (double v : x) s += v, s2 += v * v;
    return s2 - s * s / x.size();
  };
  const double ma = 32.0 / 8, mb = 29.0 / 12, na = 8, nb = 12;
  const double sp2 = (ss(a) + ss(b)) / (na + nb - 2);
  const double t = (ma - mb) / std::sqrt(sp2 / na + sp2 / nb);
  auto s = st::student_t_test(a, b);
  EXPECT_NEAR(s.t, t, 1e-12);
  EXPECT_NEAR(s.p, t_p_by_integration(t, 18), 1e-8);
  const double va = ss(a) / (na - 1) / na, vb = ss(b) / (nb - 1) / nb;
  const double df = (va + vb) * (va + vb) / (va * va / (na - 1) + vb * vb / (nb - 1));
  auto w = st::welch_t_test(a, b);
  EXPECT_NEAR(w.t, (ma - mb) / std::sqrt(va + vb), 1e-12);
  EXPECT_NEAR(w.df, df, 1e-10);
  EXPECT_NEAR(w.p, t_p_by_integration(w.t, df), 1e-8);
  EXPECT_NEAR(st::cohen_d(a, b), (ma - mb) / std::sqrt(sp2), 1e-12);
}

TEST(TTest, DegenerateInput) {
  EXPECT_THROW(st::student_t_test(std::vector<double>{1}, std::vector<double>{1, 2}), std::invalid_argument);
  EXPECT_THROW(st::welch_t_test(std::vector<double>{1, 2}, std::vector<double>{}), std::invalid_argument);
  auto r = st::student_t_test(std::vector<double>{3, 3}, std::vector<double>{3, 3, 3});
  EXPECT_TRUE(std::isnan(r.t));
  EXPECT_TRUE(std::isnan(r.p));
  EXPECT_TRUE(std::isnan(st::cohen_d(std::vector<double>{3, 3}, std::vector<double>{3, 3})));
  EXPECT_NEAR(st::sample_sd_from_population_sd(1.0, 5), std::sqrt(1.25), 1e-15);
}

TEST(CohenD, SleepData) {
  const double sd1 = std::sqrt(st::sample_variance(kSleep1)), sd2 = std::sqrt(st::sample_variance(kSleep2));
  EXPECT_NEAR(st::cohen_d(kSleep1, kSleep2), (0.75 - 2.33) / std::sqrt((sd1 * sd1 + sd2 * sd2) / 2), 1e-12);
  EXPECT_NEAR(st::cohen_d(kSleep1, kSleep2), -0.8321, 1e-4);
}

TEST(MannWhitney, Midranks) {
  auto r = st::midranks({10, 20, 10, 30, 20, 20});
  std::vector<double> want{1.5, 4, 1.5, 6, 4, 4};
  EXPECT_EQ(r, want);
}

TEST(MannWhitney, ExactDistributionMatchesBruteForce) {
  for (auto [na, nb] : {std::pair<int, int>{1, 1}, {3, 4}, {4, 5}, {6, 3}, {7, 7}}) {
    const int n = na + nb;
    std::vector<double> counts(na * nb + 1, 0.0);
    double total = 0;
    for (unsigned mask = 0; mask < (1u << n); ++mask) {
      if (__builtin_popcount(mask) != na) continue;
      // Values 1..n; the first sample holds the positions in mask. U = #(a_i > b_j).
      int u = 0;
      for (int i = 0; i < n; ++i)
        if (mask >> i & 1u)
          for (int j = 0; j < n; ++j)
            if (!(mask >> j & 1u) && i > j) ++u;
      counts[u] += 1;
      total += 1;
    }
    auto dist = st::mann_whitney_exact_distribution(na, nb);
    ASSERT_EQ(dist.size(), counts.size());
    for (std::size_t u = 0; u < dist.size(); ++u) EXPECT_NEAR(dist[u], counts[u] / total, 1e-14) << na << "," << nb << " U=" << u;
  }
}

TEST(MannWhitney, ExactPValueWithoutTies) {
  // Complete separation of 4 vs 5: U = 0, p = 2 / C(9, 4) = 2/126 (R: wilcox.test gives 0.01587).
  auto r = st::mann_whitney_u({1, 2, 3, 4}, {5, 6, 7, 8, 9});
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.u, 0);
  EXPECT_NEAR(r.p, 2.0 / 126.0, 1e-14);
  auto flipped = st::mann_whitney_u({5, 6, 7, 8, 9}, {1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(flipped.u, 20);
  EXPECT_NEAR(flipped.p, 2.0 / 126.0, 1e-14);
  // Interleaved: p is 1 (capped).
  EXPECT_DOUBLE_EQ(st::mann_whitney_u({1, 4}, {2, 3}).p, 1.0);
}

TEST(MannWhitney, SleepDataNormalApproximationMatchesR) {
  // R: wilcox.test(extra ~ group, data = sleep) → W = 25.5, p-value = 0.06933 (ties: normal
  // approximation with continuity correction).
  auto r = st::mann_whitney_u(kSleep1, kSleep2);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.u, 25.5);
  EXPECT_NEAR(r.p, 0.06933, 5e-6);
  EXPECT_NEAR(r.p, normal_p_by_integration(r.z), 1e-10);
}

TEST(MannWhitney, TieCorrectedVarianceByHand) {
  std::vector<double> a{1, 2, 2, 3, 5}, b{2, 3, 4, 4, 5, 5};
  // Pooled ranks: 1→1, 2→3 (×3), 3→5.5 (×2), 4→7.5 (×2), 5→10 (×3); R_a = 1+3+3+5.5+10 = 22.5.
  const double u = 22.5 - 15;
  const double tie = (27 - 3) + (8 - 2) + (8 - 2) + (27 - 3);
  const double var = 5.0 * 6 / 12 * (12 - tie / (11.0 * 10));
  const double z = (u - 15 + 0.5) / std::sqrt(var);
  auto r = st::mann_whitney_u(a, b);
  EXPECT_DOUBLE_EQ(r.u, u);
  EXPECT_NEAR(r.z, z, 1e-12);
  EXPECT_NEAR(r.p, normal_p_by_integration(z), 1e-10);
  auto all_tied = st::mann_whitney_u({3, 3}, {3, 3, 3});
  EXPECT_TRUE(std::isnan(all_tied.p));
  EXPECT_THROW(st::mann_whitney_u({}, {1}), std::invalid_argument);
}

TEST(Reliability, ReverseKeyingAndSubscales) {
  EXPECT_EQ(st::reverse_key(1, 1, 5), 5);
  EXPECT_EQ(st::reverse_key(2, 1, 7), 6);
  EXPECT_THROW(st::reverse_key(6, 1, 5), std::invalid_argument);
  std::vector<st::ScaleItem> items{{"a", false, 1, 5}, {"b", true, 1, 5}, {"c", false, 1, 5}};
  st::AnswerMatrix m{{5, 1, 5}, {2, std::nullopt, 4}, {std::nullopt, std::nullopt, std::nullopt}};
  auto s = st::subscale_scores(items, m);
  EXPECT_DOUBLE_EQ(*s[0], 5.0);
  EXPECT_DOUBLE_EQ(*s[1], 3.0);
  EXPECT_FALSE(s[2].has_value());
  EXPECT_THROW(st::subscale_scores(items, {{1, 2}}), std::invalid_argument);
}

TEST(Reliability, CronbachAlphaMatchesCovarianceForm) {
  // α = k² · mean off-diagonal covariance / Σ of the whole covariance matrix (an algebraically
  // different route to the same number).
  std::vector<std::vector<double>> raw{{4, 2, 5, 4}, {3, 3, 4, 3}, {5, 1, 5, 5}, {2, 4, 2, 3}, {4, 3, 3, 4}, {1, 5, 2, 1}};
  std::vector<st::ScaleItem> items{{"i1", false, 1, 5}, {"i2", true, 1, 5}, {"i3", false, 1, 5}, {"i4", false, 1, 5}};
  st::AnswerMatrix m;
  std::vector<std::vector<double>> keyed;
  for (auto& row : raw) {
    m.push_back({row[0], row[1], row[2], row[3]});
    keyed.push_back({row[0], 6 - row[1], row[2], row[3]});
  }
  const std::size_t k = 4, n = keyed.size();
  std::vector<double> mean(k, 0);
  for (auto& r : keyed)
    for (std::size_t i = 0; i < k; ++i) mean[i] += r[i] / n;
  double total = 0, off = 0;
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = 0; j < k; ++j) {
      double c = 0;
      for (auto& r : keyed) c += (r[i] - mean[i]) * (r[j] - mean[j]);
      c /= (n - 1);
      total += c;
      if (i != j) off += c;
    }
  const double expected = k * k * (off / (k * (k - 1))) / total;
  auto a = st::cronbach_alpha(items, m);
  EXPECT_EQ(a.n_cases, n);
  EXPECT_NEAR(a.alpha, expected, 1e-12);
  EXPECT_GT(a.alpha, 0.8);  // these items agree strongly once i2 is reverse-keyed
  // Two identical items: α = 1. A missing answer drops that case (listwise).
  st::AnswerMatrix same{{1, 1}, {3, 3}, {5, 5}, {2, std::nullopt}};
  auto b = st::cronbach_alpha({{"x", false, 1, 5}, {"y", false, 1, 5}}, same);
  EXPECT_NEAR(b.alpha, 1.0, 1e-12);
  EXPECT_EQ(b.n_cases, 3u);
  EXPECT_TRUE(std::isnan(st::cronbach_alpha({{"x", false, 1, 5}}, {{1}, {2}}).alpha));
}
