// Weighted, L2-regularised logistic regression fitted by Newton's method: the small, convex,
// deterministic classifier the two-sample test (c2st.hpp) trains once per fold.
#pragma once
#include <Eigen/Core>

namespace startle::motion {

// Parameters θ = [w; b]: P(label 1 | x) = σ(x·w + b).
struct LogisticModel {
  Eigen::VectorXd w;
  double b = 0;
  double probability(const Eigen::VectorXd& x) const;
};

// The objective Σ_i s_i [log(1 + e^{z_i}) − t_i z_i] + (l2 / 2)·|w|², z = Xθ; the intercept is
// not penalised. x: n × d rows, t: labels in {0, 1}, s: per-row weights ≥ 0, theta: d + 1.
double logistic_objective(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2,
                          const Eigen::VectorXd& theta);
Eigen::VectorXd logistic_gradient(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2,
                                  const Eigen::VectorXd& theta);

// Newton steps with a backtracking line search until the gradient vanishes (l2 > 0 keeps the
// problem strictly convex even for separable data). Throws std::invalid_argument for bad shapes,
// labels outside {0, 1}, negative weights or l2 ≤ 0.
LogisticModel fit_logistic(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2,
                           int max_iterations = 100);

}  // namespace startle::motion
