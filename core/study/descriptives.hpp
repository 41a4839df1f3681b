// Descriptive statistics of one sample (one item, one group): n, mean, SD, median, quartiles.
#pragma once
#include <cstddef>
#include <vector>

namespace startle::study {

struct Descriptives {
  std::size_t n = 0;
  double mean = 0;    // NaN when n == 0
  double sd = 0;      // sample SD (n − 1 denominator); NaN when n < 2
  double median = 0;  // NaN when n == 0
  double q1 = 0;      // quartiles by linear interpolation between order statistics
  double q3 = 0;      // (Hyndman–Fan type 7, the R / NumPy default)
  double iqr = 0;     // q3 − q1
  double min = 0;
  double max = 0;
};

// Quantile p in [0, 1] of an ascending-sorted sample (type 7). NaN for an empty sample.
double sorted_quantile(const std::vector<double>& sorted, double p);

double mean_of(const std::vector<double>& x);
// Sample variance (n − 1); NaN when n < 2. Two-pass, so large offsets do not lose precision.
double sample_variance(const std::vector<double>& x);

Descriptives describe(const std::vector<double>& x);

}  // namespace startle::study
