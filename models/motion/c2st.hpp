// Classifier two-sample test (C2ST): how well a cross-validated classifier tells two sets of
// feature vectors apart. 0.5 = indistinguishable to it, 1.0 = always told apart.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace startle::motion {

struct C2stOptions {
  int folds = 5;
  // Each repeat draws a new balanced subsample and new folds; the accuracy is their mean, which
  // steadies the estimate when one set is subsampled.
  int repeats = 5;
  double l2 = 1.0;  // on standardised features; fixed, not tuned per data set
  std::uint64_t seed = 1;
};

struct C2stResult {
  double accuracy = 0;                   // mean over repeats of the pooled held-out accuracy
  std::vector<double> repeat_accuracies;
  std::size_t n_per_set = 0;             // rows of each set used (the smaller set's size)
};

// `a` and `b` hold one feature vector per row. The larger set is subsampled (seeded) to the
// smaller's size. Folds keep every group (e.g. a motion-capture actor) whole, so the classifier is
// tested on people it did not train on instead of recognising them; a group name found in both
// sets is one group (its rows of both sets share a fold); an empty group list makes every row its
// own group. Groups are dealt to folds largest first, each to the fold holding the fewest rows of
// its set, which keeps each fold's share of both sets close. Per fold: standardise with
// the training rows' mean and deviation, fit L2 logistic regression with the two sets weighted
// equally (folds of uneven group sizes would otherwise teach a prior), classify the held-out
// rows. Throws std::invalid_argument for fewer than 2 rows or 2 groups in a set, mismatched
// widths, non-finite values or folds < 2.
C2stResult c2st(const Eigen::MatrixXd& a, const std::vector<std::string>& groups_a, const Eigen::MatrixXd& b,
                const std::vector<std::string>& groups_b, const C2stOptions& options);

}  // namespace startle::motion
