#include "models/sound/eval/grouped_folds.hpp"

#include <algorithm>
#include <map>
#include <random>
#include <stdexcept>

namespace startle::sound::eval {

std::vector<int> grouped_folds(const std::vector<int>& labels, const std::vector<std::string>& groups, int k, std::uint64_t seed) {
  if (k < 2) throw std::invalid_argument("k-fold needs k >= 2");
  if (labels.size() != groups.size()) throw std::invalid_argument("grouped_folds: labels and groups differ in length");
  std::map<std::string, std::vector<std::size_t>> members;
  std::map<std::string, int> group_label;
  std::vector<std::string> order;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if (!members.count(groups[i])) {
      order.push_back(groups[i]);
      group_label[groups[i]] = labels[i];
    }
    members[groups[i]].push_back(i);
  }
  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
  std::shuffle(order.begin(), order.end(), rng);
  std::stable_sort(order.begin(), order.end(), [&](const std::string& a, const std::string& b) { return members[a].size() > members[b].size(); });
  std::map<int, std::vector<int>> per_class_count;
  std::vector<int> total(k, 0), fold(labels.size(), 0);
  for (const auto& g : order) {
    auto& counts = per_class_count[group_label[g]];
    if (counts.empty()) counts.assign(k, 0);
    int best = 0;
    for (int f = 1; f < k; ++f)
      if (counts[f] < counts[best] || (counts[f] == counts[best] && total[f] < total[best])) best = f;
    for (auto i : members[g]) fold[i] = best;
    counts[best] += static_cast<int>(members[g].size());
    total[best] += static_cast<int>(members[g].size());
  }
  return fold;
}

}  // namespace startle::sound::eval
