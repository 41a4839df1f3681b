// Two-sample t-tests (Student's pooled-variance and Welch's) and Cohen's d, from raw samples
// or from summary statistics (mean, sample SD, n) — the latter is how published tables such
// as the paper's Table 3 are checked.
#pragma once
#include <cstddef>
#include <vector>

namespace startle::study {

struct SummaryStats {
  double mean = 0;
  double sd = 0;  // sample SD (n − 1 denominator)
  std::size_t n = 0;
};

struct TTestResult {
  double t = 0;   // (mean_a − mean_b) / standard error; NaN when undefined (e.g. zero variance)
  double df = 0;  // degrees of freedom (Welch: Welch–Satterthwaite, not an integer)
  double p = 0;   // two-sided
};

// Both need n >= 2 in each group (else std::invalid_argument).
TTestResult student_t_test(const SummaryStats& a, const SummaryStats& b);
TTestResult welch_t_test(const SummaryStats& a, const SummaryStats& b);
TTestResult student_t_test(const std::vector<double>& a, const std::vector<double>& b);
TTestResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

// (mean_a − mean_b) / pooled SD. NaN when the pooled SD is zero.
double cohen_d(const SummaryStats& a, const SummaryStats& b);
double cohen_d(const std::vector<double>& a, const std::vector<double>& b);

SummaryStats summarize(const std::vector<double>& x);

// A population SD (n denominator, e.g. NumPy's default std) converted to the sample SD.
double sample_sd_from_population_sd(double population_sd, std::size_t n);

}  // namespace startle::study
