#include "core/study/mann_whitney.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "core/study/distributions.hpp"

namespace startle::study {

std::vector<double> midranks(const std::vector<double>& values) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return values[i] < values[j]; });
  std::vector<double> ranks(values.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && values[order[j + 1]] == values[order[i]]) ++j;
    const double rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) ranks[order[k]] = rank;
    i = j + 1;
  }
  return ranks;
}

std::vector<double> mann_whitney_exact_distribution(std::size_t na, std::size_t nb) {
  // count[m][n][u] = count[m-1][n][u-n] + count[m][n-1][u]: the largest value belongs to the
  // first sample (and beats all n of the second) or to the second. Kept as probabilities,
  // updated in place over n so memory is O(na * na*nb) rather than cubic.
  const std::size_t max_u = na * nb;
  // prob[m] is the distribution for (m, current n).
  std::vector<std::vector<double>> prob(na + 1);
  for (std::size_t m = 0; m <= na; ++m) prob[m].assign(max_u + 1, 0.0);
  for (std::size_t m = 0; m <= na; ++m) prob[m][0] = 1.0;  // n = 0: U is always 0
  for (std::size_t n = 1; n <= nb; ++n) {
    // m = 0 stays {1 at U=0}. For m >= 1 combine with weights m/(m+n) and n/(m+n).
    for (std::size_t m = 1; m <= na; ++m) {
      std::vector<double> next(max_u + 1, 0.0);
      const double w_first = static_cast<double>(m) / static_cast<double>(m + n);
      const double w_second = static_cast<double>(n) / static_cast<double>(m + n);
      const std::size_t limit = m * n;
      for (std::size_t u = 0; u <= limit; ++u) {
        double v = w_second * prob[m][u];  // prob[m] still holds (m, n-1)
        if (u >= n) v += w_first * prob[m - 1][u - n];  // prob[m-1] already holds (m-1, n)
        next[u] = v;
      }
      prob[m].swap(next);
    }
  }
  return prob[na];
}

MannWhitneyResult mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b,
                                 const MannWhitneyOptions& options) {
  if (a.empty() || b.empty()) throw std::invalid_argument("Mann-Whitney U needs at least one value per group");
  for (double v : a)
    if (std::isnan(v)) throw std::invalid_argument("Mann-Whitney U: NaN value");
  for (double v : b)
    if (std::isnan(v)) throw std::invalid_argument("Mann-Whitney U: NaN value");
  std::vector<double> all(a);
  all.insert(all.end(), b.begin(), b.end());
  const auto ranks = midranks(all);
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  const double n = na + nb;
  double rank_sum_a = 0;
  for (std::size_t i = 0; i < a.size(); ++i) rank_sum_a += ranks[i];

  MannWhitneyResult r;
  r.u = rank_sum_a - na * (na + 1.0) / 2.0;

  // Tie groups, for the variance correction and to decide on the exact test.
  std::vector<double> sorted(all);
  std::sort(sorted.begin(), sorted.end());
  double tie_term = 0;  // sum of (t^3 - t) over tie groups
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[i]) ++j;
    const double t = static_cast<double>(j - i + 1);
    tie_term += t * t * t - t;
    i = j + 1;
  }

  if (tie_term == 0.0 && a.size() < options.exact_below && b.size() < options.exact_below) {
    const auto dist = mann_whitney_exact_distribution(a.size(), b.size());
    const auto u = static_cast<std::size_t>(std::llround(r.u));
    double lower = 0, upper = 0;
    for (std::size_t k = 0; k <= u; ++k) lower += dist[k];
    for (std::size_t k = u; k < dist.size(); ++k) upper += dist[k];
    r.p = std::min(1.0, 2.0 * std::min(lower, upper));
    r.exact = true;
    return r;
  }

  const double mean_u = na * nb / 2.0;
  const double var_u = na * nb / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0)));
  if (!(var_u > 0.0)) {
    r.p = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  double diff = r.u - mean_u;
  if (options.continuity_correction) {
    const double correction = diff > 0 ? 0.5 : (diff < 0 ? -0.5 : 0.0);
    diff -= correction;
  }
  r.z = diff / std::sqrt(var_u);
  r.p = std::min(1.0, normal_two_sided_p(r.z));
  return r;
}

}  // namespace startle::study
