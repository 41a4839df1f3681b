#include "models/motion/c2st.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>

#include "models/motion/logistic_regression.hpp"

namespace startle::motion {
namespace {

using Index = Eigen::Index;

void check_set(const Eigen::MatrixXd& m, const std::vector<std::string>& groups, const char* name) {
  if (m.rows() < 2) throw std::invalid_argument(std::string("c2st: set ") + name + " needs at least 2 rows");
  if (!m.allFinite()) throw std::invalid_argument(std::string("c2st: set ") + name + " has a non-finite value");
  if (!groups.empty()) {
    if (groups.size() != static_cast<std::size_t>(m.rows()))
      throw std::invalid_argument(std::string("c2st: set ") + name + ": group count != rows");
    if (std::all_of(groups.begin(), groups.end(), [&](const std::string& g) { return g == groups.front(); }))
      throw std::invalid_argument(std::string("c2st: set ") + name +
                                  " has a single group; folds that keep groups whole cannot test it");
  }
}

// `n` of the set's rows, uniformly at random, in ascending order.
std::vector<Index> choose_rows(Index rows, Index n, std::mt19937_64& rng) {
  std::vector<Index> all(static_cast<std::size_t>(rows));
  std::iota(all.begin(), all.end(), Index{0});
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(static_cast<std::size_t>(n));
  std::sort(all.begin(), all.end());
  return all;
}

struct Labelled {
  const Eigen::MatrixXd* features;
  std::vector<Index> rows;
  std::vector<int> fold;
};

struct Bucket {
  std::vector<std::size_t> a, b;  // positions in each set's chosen rows
};

// Adds one bucket per group of a set's chosen rows (one per row without groups); a group name
// already seen in the other set joins that set's bucket.
void add_buckets(const std::vector<Index>& chosen, const std::vector<std::string>& groups, bool is_b,
                 std::map<std::string, std::size_t>& by_name, std::vector<Bucket>& buckets) {
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    std::size_t k = buckets.size();
    if (groups.empty()) {
      buckets.emplace_back();
    } else {
      const auto [it, fresh] = by_name.emplace(groups[static_cast<std::size_t>(chosen[i])], k);
      if (fresh) buckets.emplace_back();
      k = it->second;
    }
    (is_b ? buckets[k].b : buckets[k].a).push_back(i);
  }
}

// The fold of each chosen row of both sets. A group's rows share one fold, in both sets: were a
// person's rows of set A in one fold and of set B in another, the classifier would learn "this
// person is B" and score below chance on their A rows.
void deal_folds(Labelled& a, Labelled& b, const std::vector<std::string>& groups_a,
                const std::vector<std::string>& groups_b, int folds, std::mt19937_64& rng) {
  std::map<std::string, std::size_t> by_name;
  std::vector<Bucket> buckets;
  add_buckets(a.rows, groups_a, false, by_name, buckets);
  add_buckets(b.rows, groups_b, true, by_name, buckets);
  // Shuffled first so groups of equal size land in random folds, then largest first so the
  // greedy deal stays even; a bucket goes to the fold holding the fewest rows of its set(s).
  std::shuffle(buckets.begin(), buckets.end(), rng);
  std::stable_sort(buckets.begin(), buckets.end(),
                   [](const Bucket& x, const Bucket& y) { return x.a.size() + x.b.size() > y.a.size() + y.b.size(); });
  std::vector<double> load_a(static_cast<std::size_t>(folds), 0), load_b(static_cast<std::size_t>(folds), 0);
  a.fold.assign(a.rows.size(), 0);
  b.fold.assign(b.rows.size(), 0);
  for (const Bucket& bucket : buckets) {
    const double wa = double(bucket.a.size()), wb = double(bucket.b.size());
    std::size_t best = 0;
    for (std::size_t f = 1; f < load_a.size(); ++f)
      if (wa * load_a[f] + wb * load_b[f] < wa * load_a[best] + wb * load_b[best]) best = f;
    for (std::size_t i : bucket.a) a.fold[i] = static_cast<int>(best);
    for (std::size_t i : bucket.b) b.fold[i] = static_cast<int>(best);
    load_a[best] += wa;
    load_b[best] += wb;
  }
}

// Held-out correct classifications of fold `f`.
std::size_t score_fold(const Labelled& a, const Labelled& b, int f, double l2) {
  std::vector<std::pair<const Labelled*, Index>> train, test;
  std::size_t train_counts[2] = {0, 0};
  for (const Labelled* set : {&a, &b})
    for (std::size_t i = 0; i < set->rows.size(); ++i) {
      auto& into = set->fold[i] == f ? test : train;
      into.emplace_back(set, set->rows[i]);
      if (set->fold[i] != f) ++train_counts[set == &b];
    }
  if (test.empty()) return 0;
  if (train_counts[0] == 0 || train_counts[1] == 0)
    throw std::invalid_argument("c2st: a fold holds every row of one set (too few groups for the folds)");
  const Index d = a.features->cols();
  Eigen::MatrixXd x(static_cast<Index>(train.size()), d);
  Eigen::VectorXd t(x.rows()), s(x.rows());
  const double total = double(train.size());
  for (std::size_t i = 0; i < train.size(); ++i) {
    const bool is_b = train[i].first == &b;
    x.row(static_cast<Index>(i)) = train[i].first->features->row(train[i].second);
    t(static_cast<Index>(i)) = is_b ? 1.0 : 0.0;
    s(static_cast<Index>(i)) = total / (2.0 * double(train_counts[is_b]));
  }
  const Eigen::RowVectorXd mean = x.colwise().mean();
  Eigen::RowVectorXd sd = ((x.rowwise() - mean).array().square().colwise().sum() / total).sqrt();
  for (Index j = 0; j < d; ++j)
    if (sd(j) < 1e-12) sd(j) = 1.0;  // a constant feature carries nothing; keep it finite
  const Eigen::MatrixXd z = (x.rowwise() - mean).array().rowwise() / sd.array();
  const LogisticModel model = fit_logistic(z, t, s, l2);
  std::size_t correct = 0;
  for (const auto& [set, row] : test) {
    const Eigen::VectorXd v = ((set->features->row(row) - mean).array() / sd.array()).transpose();
    const bool says_b = model.probability(v) >= 0.5;
    if (says_b == (set == &b)) ++correct;
  }
  return correct;
}

}  // namespace

C2stResult c2st(const Eigen::MatrixXd& a, const std::vector<std::string>& groups_a, const Eigen::MatrixXd& b,
                const std::vector<std::string>& groups_b, const C2stOptions& o) {
  check_set(a, groups_a, "A");
  check_set(b, groups_b, "B");
  if (a.cols() != b.cols() || a.cols() < 1) throw std::invalid_argument("c2st: the two sets have different feature counts");
  if (o.folds < 2) throw std::invalid_argument("c2st: folds must be >= 2");
  if (o.repeats < 1) throw std::invalid_argument("c2st: repeats must be >= 1");
  C2stResult r;
  r.n_per_set = static_cast<std::size_t>(std::min(a.rows(), b.rows()));
  const Index n = static_cast<Index>(r.n_per_set);
  std::mt19937_64 rng(o.seed);
  for (int rep = 0; rep < o.repeats; ++rep) {
    Labelled la{&a, choose_rows(a.rows(), n, rng), {}}, lb{&b, choose_rows(b.rows(), n, rng), {}};
    deal_folds(la, lb, groups_a, groups_b, o.folds, rng);
    std::size_t correct = 0;
    for (int f = 0; f < o.folds; ++f) correct += score_fold(la, lb, f, o.l2);
    r.repeat_accuracies.push_back(double(correct) / double(2 * n));
  }
  r.accuracy = std::accumulate(r.repeat_accuracies.begin(), r.repeat_accuracies.end(), 0.0) / double(o.repeats);
  return r;
}

}  // namespace startle::motion
