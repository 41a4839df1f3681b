// Multi-item scales: reverse keying, per-participant subscale scores and Cronbach's alpha.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace startle::study {

// A reverse-keyed answer on a scale [min, max] is mirrored: x -> min + max − x.
double reverse_key(double value, double scale_min, double scale_max);

struct ScaleItem {
  std::string name;
  bool reverse = false;
  double scale_min = 1;
  double scale_max = 5;
};

// answers[participant][item] (nullopt = not answered), items in the same order as `items`.
using AnswerMatrix = std::vector<std::vector<std::optional<double>>>;

// Mean of the (reverse-keyed where flagged) answered items per participant; nullopt for a
// participant who answered none of them.
std::vector<std::optional<double>> subscale_scores(const std::vector<ScaleItem>& items, const AnswerMatrix& answers);

struct AlphaResult {
  double alpha = 0;          // NaN when undefined (fewer than 2 items or 2 complete cases, zero variance)
  std::size_t n_cases = 0;   // participants with every item answered (listwise deletion)
  std::size_t n_items = 0;
};

// Cronbach's alpha = k/(k−1) · (1 − Σ var(item) / var(total)), on reverse-keyed answers.
AlphaResult cronbach_alpha(const std::vector<ScaleItem>& items, const AnswerMatrix& answers);

}  // namespace startle::study
