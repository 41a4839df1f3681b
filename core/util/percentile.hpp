// The q-quantile (0..1) of a sample with linear interpolation between order statistics (numpy's
// default), as the eval commands report error distributions; 0 for an empty sample.
#pragma once
#include <algorithm>
#include <cstddef>
#include <vector>

namespace startle {

inline double interpolated_percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

}  // namespace startle
