// Probability distributions the study statistics need (t, normal), built on our own
// regularised incomplete beta function so p-values do not depend on an external library.
#pragma once

namespace startle::study {

// I_x(a, b) for a, b > 0 and 0 <= x <= 1; throws std::domain_error outside that domain.
double regularized_incomplete_beta(double a, double b, double x);

// P(T <= t) for Student's t with `df` > 0 degrees of freedom (df need not be an integer).
double student_t_cdf(double t, double df);

// Two-sided p-value P(|T| >= |t|). NaN when t or df is NaN.
double student_t_two_sided_p(double t, double df);

// Standard normal P(Z <= z) and two-sided P(|Z| >= |z|).
double normal_cdf(double z);
double normal_two_sided_p(double z);

}  // namespace startle::study
