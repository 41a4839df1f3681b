#include "core/study/reliability.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/study/descriptives.hpp"

namespace startle::study {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_shape(const std::vector<ScaleItem>& items, const AnswerMatrix& answers) {
  for (std::size_t p = 0; p < answers.size(); ++p)
    if (answers[p].size() != items.size())
      throw std::invalid_argument("answer row " + std::to_string(p) + " has " + std::to_string(answers[p].size()) +
                                  " values for " + std::to_string(items.size()) + " items");
}

double keyed(const ScaleItem& item, double v) { return item.reverse ? reverse_key(v, item.scale_min, item.scale_max) : v; }
}  // namespace

double reverse_key(double value, double scale_min, double scale_max) {
  if (!(scale_min < scale_max)) throw std::invalid_argument("reverse_key: scale min must be below max");
  if (value < scale_min || value > scale_max)
    throw std::invalid_argument("reverse_key: value " + std::to_string(value) + " outside the scale [" +
                                std::to_string(scale_min) + ", " + std::to_string(scale_max) + "]");
  return scale_min + scale_max - value;
}

std::vector<std::optional<double>> subscale_scores(const std::vector<ScaleItem>& items, const AnswerMatrix& answers) {
  check_shape(items, answers);
  std::vector<std::optional<double>> scores;
  scores.reserve(answers.size());
  for (const auto& row : answers) {
    double sum = 0;
    int count = 0;
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (!row[i]) continue;
      sum += keyed(items[i], *row[i]);
      ++count;
    }
    scores.push_back(count ? std::optional<double>(sum / count) : std::nullopt);
  }
  return scores;
}

AlphaResult cronbach_alpha(const std::vector<ScaleItem>& items, const AnswerMatrix& answers) {
  check_shape(items, answers);
  AlphaResult r;
  r.n_items = items.size();
  std::vector<std::vector<double>> columns(items.size());
  std::vector<double> totals;
  for (const auto& row : answers) {
    bool complete = true;
    for (const auto& v : row) complete = complete && v.has_value();
    if (!complete) continue;
    double total = 0;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const double v = keyed(items[i], *row[i]);
      columns[i].push_back(v);
      total += v;
    }
    totals.push_back(total);
  }
  r.n_cases = totals.size();
  if (items.size() < 2 || totals.size() < 2) {
    r.alpha = kNaN;
    return r;
  }
  double item_variance_sum = 0;
  for (const auto& c : columns) item_variance_sum += sample_variance(c);
  const double total_variance = sample_variance(totals);
  const double k = static_cast<double>(items.size());
  r.alpha = total_variance > 0 ? k / (k - 1.0) * (1.0 - item_variance_sum / total_variance) : kNaN;
  return r;
}

}  // namespace startle::study
