#include "core/study/descriptives.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace startle::study {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double sorted_quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  if (!(p >= 0.0 && p <= 1.0)) throw std::domain_error("quantile: p must lie in [0, 1]");
  const double h = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const auto hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

double mean_of(const std::vector<double>& x) {
  if (x.empty()) return kNaN;
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double sample_variance(const std::vector<double>& x) {
  if (x.size() < 2) return kNaN;
  const double m = mean_of(x);
  double ss = 0;
  for (double v : x) ss += (v - m) * (v - m);
  return ss / static_cast<double>(x.size() - 1);
}

Descriptives describe(const std::vector<double>& x) {
  Descriptives d;
  d.n = x.size();
  std::vector<double> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  d.mean = mean_of(x);
  d.sd = std::sqrt(sample_variance(x));
  d.median = sorted_quantile(sorted, 0.5);
  d.q1 = sorted_quantile(sorted, 0.25);
  d.q3 = sorted_quantile(sorted, 0.75);
  d.iqr = d.q3 - d.q1;
  d.min = sorted.empty() ? kNaN : sorted.front();
  d.max = sorted.empty() ? kNaN : sorted.back();
  return d;
}

}  // namespace startle::study
