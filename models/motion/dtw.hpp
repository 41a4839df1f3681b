// Dynamic time warping between two motions (columns = frames), the distance behind the
// realism and diversity scores.
#pragma once
#include <Eigen/Core>

namespace startle::motion {

// Minimum over monotone alignments of the summed Euclidean frame distances, divided by
// (n + m) so motions of different lengths compare fairly. Throws on empty inputs or a row
// count mismatch.
double dtw_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

}  // namespace startle::motion
