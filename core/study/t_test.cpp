#include "core/study/t_test.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/study/descriptives.hpp"
#include "core/study/distributions.hpp"

namespace startle::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require_two(const SummaryStats& a, const SummaryStats& b, const char* test) {
  if (a.n < 2 || b.n < 2)
    throw std::invalid_argument(std::string(test) + " needs at least 2 values per group (got " +
                                std::to_string(a.n) + " and " + std::to_string(b.n) + ")");
  if (!(a.sd >= 0.0) || !(b.sd >= 0.0)) throw std::invalid_argument(std::string(test) + ": SD must be >= 0");
}

double pooled_variance(const SummaryStats& a, const SummaryStats& b) {
  const double na = static_cast<double>(a.n), nb = static_cast<double>(b.n);
  return ((na - 1.0) * a.sd * a.sd + (nb - 1.0) * b.sd * b.sd) / (na + nb - 2.0);
}

TTestResult finish(double diff, double se, double df) {
  TTestResult r;
  r.df = df;
  r.t = se > 0.0 ? diff / se : kNaN;
  r.p = std::isnan(r.t) || std::isnan(df) ? kNaN : student_t_two_sided_p(r.t, df);
  return r;
}

}  // namespace

SummaryStats summarize(const std::vector<double>& x) {
  return {mean_of(x), std::sqrt(sample_variance(x)), x.size()};
}

TTestResult student_t_test(const SummaryStats& a, const SummaryStats& b) {
  require_two(a, b, "Student's t-test");
  const double na = static_cast<double>(a.n), nb = static_cast<double>(b.n);
  const double se = std::sqrt(pooled_variance(a, b) * (1.0 / na + 1.0 / nb));
  return finish(a.mean - b.mean, se, na + nb - 2.0);
}

TTestResult welch_t_test(const SummaryStats& a, const SummaryStats& b) {
  require_two(a, b, "Welch's t-test");
  const double va = a.sd * a.sd / static_cast<double>(a.n);
  const double vb = b.sd * b.sd / static_cast<double>(b.n);
  const double se2 = va + vb;
  const double df = se2 > 0.0 ? se2 * se2 / (va * va / static_cast<double>(a.n - 1) +
                                              vb * vb / static_cast<double>(b.n - 1))
                              : kNaN;
  return finish(a.mean - b.mean, std::sqrt(se2), df);
}

TTestResult student_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  return student_t_test(summarize(a), summarize(b));
}

TTestResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  return welch_t_test(summarize(a), summarize(b));
}

double cohen_d(const SummaryStats& a, const SummaryStats& b) {
  require_two(a, b, "Cohen's d");
  const double sp = std::sqrt(pooled_variance(a, b));
  return sp > 0.0 ? (a.mean - b.mean) / sp : kNaN;
}

double cohen_d(const std::vector<double>& a, const std::vector<double>& b) {
  return cohen_d(summarize(a), summarize(b));
}

double sample_sd_from_population_sd(double population_sd, std::size_t n) {
  if (n < 2) throw std::invalid_argument("sample SD needs n >= 2");
  return population_sd * std::sqrt(static_cast<double>(n) / static_cast<double>(n - 1));
}

}  // namespace startle::study
