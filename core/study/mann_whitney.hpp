// Mann–Whitney U test (Wilcoxon rank-sum) for two independent samples: exact null
// distribution for small samples without ties, otherwise the normal approximation with tie
// and continuity correction (the conventions of R's wilcox.test).
#pragma once
#include <cstddef>
#include <vector>

namespace startle::study {

struct MannWhitneyResult {
  double u = 0;        // U of the first sample: R_a − n_a (n_a + 1) / 2 (midranks for ties)
  double p = 0;        // two-sided; NaN when every value is tied (no information)
  bool exact = false;  // true: exact null distribution; false: normal approximation
  double z = 0;        // the continuity-corrected z of the approximation (0 when exact)
};

struct MannWhitneyOptions {
  // Exact distribution when there are no ties and both samples are smaller than this.
  std::size_t exact_below = 50;
  bool continuity_correction = true;
};

// Midranks (1-based; tied values share the mean of their ranks) of `values`, in input order.
std::vector<double> midranks(const std::vector<double>& values);

// Number of rank arrangements giving each U = 0 .. na*nb when there are no ties, as
// probabilities (each divided by C(na+nb, na)).
std::vector<double> mann_whitney_exact_distribution(std::size_t na, std::size_t nb);

// Both samples must be non-empty (std::invalid_argument otherwise).
MannWhitneyResult mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b,
                                 const MannWhitneyOptions& options = {});

}  // namespace startle::study
