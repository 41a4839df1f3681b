#include "models/motion/logistic_regression.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace startle::motion {
namespace {

// log(1 + e^z) without overflow for large |z|.
double softplus(double z) { return std::max(z, 0.0) + std::log1p(std::exp(-std::abs(z))); }
double sigmoid(double z) { return z >= 0 ? 1.0 / (1.0 + std::exp(-z)) : std::exp(z) / (1.0 + std::exp(z)); }

Eigen::VectorXd scores(const Eigen::MatrixXd& x, const Eigen::VectorXd& theta) {
  return (x * theta.head(x.cols())).array() + theta(x.cols());
}

void check(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2) {
  if (t.size() != x.rows() || s.size() != x.rows()) throw std::invalid_argument("logistic regression: label/weight count != rows");
  if (!(l2 > 0)) throw std::invalid_argument("logistic regression: l2 must be > 0");
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (t(i) != 0.0 && t(i) != 1.0) throw std::invalid_argument("logistic regression: labels must be 0 or 1");
    if (!(s(i) >= 0)) throw std::invalid_argument("logistic regression: weights must be >= 0");
  }
  if (!x.allFinite()) throw std::invalid_argument("logistic regression: non-finite feature");
}

}  // namespace

double LogisticModel::probability(const Eigen::VectorXd& x) const { return sigmoid(x.dot(w) + b); }

double logistic_objective(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2,
                          const Eigen::VectorXd& theta) {
  const Eigen::VectorXd z = scores(x, theta);
  double f = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) f += s(i) * (softplus(z(i)) - t(i) * z(i));
  return f + 0.5 * l2 * theta.head(x.cols()).squaredNorm();
}

Eigen::VectorXd logistic_gradient(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2,
                                  const Eigen::VectorXd& theta) {
  const Eigen::VectorXd z = scores(x, theta);
  Eigen::VectorXd r(z.size());
  for (Eigen::Index i = 0; i < z.size(); ++i) r(i) = s(i) * (sigmoid(z(i)) - t(i));
  Eigen::VectorXd g(theta.size());
  g.head(x.cols()) = x.transpose() * r + l2 * theta.head(x.cols());
  g(x.cols()) = r.sum();
  return g;
}

LogisticModel fit_logistic(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& s, double l2,
                           int max_iterations) {
  check(x, t, s, l2);
  const Eigen::Index d = x.cols();
  Eigen::MatrixXd xa(x.rows(), d + 1);
  xa << x, Eigen::VectorXd::Ones(x.rows());
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(d + 1);
  double f = logistic_objective(x, t, s, l2, theta);
  const double scale = 1.0 + s.sum();
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::VectorXd g = logistic_gradient(x, t, s, l2, theta);
    if (g.lpNorm<Eigen::Infinity>() < 1e-10 * scale) break;
    const Eigen::VectorXd z = xa * theta;
    Eigen::VectorXd curvature(z.size());
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      const double p = sigmoid(z(i));
      curvature(i) = s(i) * p * (1 - p);
    }
    Eigen::MatrixXd h = xa.transpose() * curvature.asDiagonal() * xa;
    h.diagonal().head(d).array() += l2;
    // The unpenalised intercept's curvature can vanish when every row is predicted with
    // certainty; a tiny ridge keeps the solve defined without moving the optimum noticeably.
    h(d, d) += 1e-12 * scale;
    const Eigen::VectorXd step = -h.ldlt().solve(g);
    const double slope = g.dot(step);
    double a = 1.0;
    bool moved = false;
    for (int k = 0; k < 40; ++k, a *= 0.5) {
      const Eigen::VectorXd next = theta + a * step;
      const double fn = logistic_objective(x, t, s, l2, next);
      if (fn <= f + 1e-4 * a * slope) {
        theta = next;
        moved = f - fn > 1e-15 * std::abs(f);
        f = fn;
        break;
      }
    }
    if (!moved) break;
  }
  return {theta.head(d), theta(d)};
}

}  // namespace startle::motion
