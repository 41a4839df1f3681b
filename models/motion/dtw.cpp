#include "models/motion/dtw.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <vector>

namespace startle::motion {

double dtw_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.cols() == 0 || b.cols() == 0 || a.rows() != b.rows()) throw std::invalid_argument("dtw: empty or mismatched motions");
  const Eigen::Index n = a.cols(), m = b.cols();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> prev(static_cast<std::size_t>(m + 1), inf), cur(static_cast<std::size_t>(m + 1), inf);
  prev[0] = 0;
  for (Eigen::Index i = 1; i <= n; ++i) {
    cur[0] = inf;
    for (Eigen::Index j = 1; j <= m; ++j) {
      const double d = (a.col(i - 1) - b.col(j - 1)).norm();
      cur[j] = d + std::min({prev[j], cur[j - 1], prev[j - 1]});
    }
    std::swap(prev, cur);
  }
  return prev[m] / double(n + m);
}

}  // namespace startle::motion
