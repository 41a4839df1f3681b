#include "core/pipeline/early_decision.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace startle::pipeline {
namespace {

std::size_t top_of(const std::vector<float>& p) { return static_cast<std::size_t>(std::max_element(p.begin(), p.end()) - p.begin()); }

}  // namespace

bool early_clip_decides(const EarlyDecisionRule& rule, const std::vector<float>& now, const std::vector<float>& previous) {
  if (now.empty()) return false;
  const std::size_t top = top_of(now);
  if (now[top] >= rule.min_probability) return true;
  if (previous.empty()) return false;
  if (previous.size() != now.size()) throw std::invalid_argument("early decision: the two clips have different class counts");
  const std::size_t before = top_of(previous);
  return before == top && now[top] >= rule.agree_min_probability && previous[before] >= rule.agree_min_probability;
}

void check_early_decision_rule(const EarlyDecisionRule& rule) {
  if (!(std::isfinite(rule.min_probability) && rule.min_probability >= 0))
    throw std::invalid_argument("sound.early_min_probability must be a finite number >= 0");
  if (!(std::isfinite(rule.agree_min_probability) && rule.agree_min_probability >= 0))
    throw std::invalid_argument("sound.early_agree_min_probability must be a finite number >= 0");
}

}  // namespace startle::pipeline
