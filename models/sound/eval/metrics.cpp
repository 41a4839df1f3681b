#include "models/sound/eval/metrics.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

namespace startle::sound::eval {

Metrics compute_metrics(const std::vector<std::string>& classes, const std::vector<Prediction>& predictions) {
  const int k = static_cast<int>(classes.size());
  Metrics m;
  m.classes = classes;
  m.confusion.assign(k, std::vector<int>(k, 0));
  m.per_class.assign(k, {});
  std::map<std::string, std::pair<int, int>> sources;
  int correct = 0, top2 = 0;
  for (const auto& p : predictions) {
    if (p.label < 0 || p.label >= k || static_cast<int>(p.probs.size()) != k) throw std::invalid_argument("compute_metrics: prediction does not match the class list");
    std::vector<int> order(k);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return p.probs[a] > p.probs[b]; });
    const int pred = order[0];
    ++m.confusion[p.label][pred];
    correct += pred == p.label;
    top2 += pred == p.label || (k > 1 && order[1] == p.label);
    auto& s = sources[p.source];
    s.first += pred == p.label;
    ++s.second;
  }
  m.n = static_cast<int>(predictions.size());
  m.accuracy = m.n ? static_cast<double>(correct) / m.n : 0;
  m.top2_accuracy = m.n ? static_cast<double>(top2) / m.n : 0;
  int present = 0;
  for (int c = 0; c < k; ++c) {
    auto& cs = m.per_class[c];
    for (int j = 0; j < k; ++j) {
      cs.n += m.confusion[c][j];
      cs.predicted += m.confusion[j][c];
    }
    cs.recall = cs.n ? static_cast<double>(m.confusion[c][c]) / cs.n : 0;
    cs.precision = cs.predicted ? static_cast<double>(m.confusion[c][c]) / cs.predicted : 0;
    if (cs.n) {
      m.balanced_accuracy += cs.recall;
      ++present;
    }
  }
  m.balanced_accuracy = present ? m.balanced_accuracy / present : 0;
  for (auto& [src, v] : sources) m.per_source.push_back({src, v});
  return m;
}

nlohmann::json metrics_to_json(const Metrics& m) {
  nlohmann::json per_class = nlohmann::json::object(), per_source = nlohmann::json::object();
  for (std::size_t c = 0; c < m.classes.size(); ++c)
    per_class[m.classes[c]] = {{"precision", m.per_class[c].precision}, {"recall", m.per_class[c].recall}, {"n", m.per_class[c].n}};
  for (const auto& [src, v] : m.per_source)
    per_source[src] = {{"accuracy", v.second ? static_cast<double>(v.first) / v.second : 0.0}, {"n", v.second}};
  return {{"accuracy", m.accuracy}, {"top2_accuracy", m.top2_accuracy}, {"balanced_accuracy", m.balanced_accuracy}, {"n", m.n},
          {"per_class", per_class}, {"confusion", {{"labels", m.classes}, {"matrix", m.confusion}}}, {"per_source", per_source}};
}

}  // namespace startle::sound::eval
