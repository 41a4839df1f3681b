#include "server/study/analysis_json.hpp"

#include <cmath>

namespace startle::server::study {
namespace {

using nlohmann::ordered_json;

ordered_json number(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

ordered_json t_json(const std::optional<startle::study::TTestResult>& t) {
  if (!t) return {{"t", nullptr}, {"df", nullptr}, {"p", nullptr}};
  return {{"t", number(t->t)}, {"df", number(t->df)}, {"p", number(t->p)}};
}

}  // namespace

ordered_json descriptives_json(const startle::study::Descriptives& d) {
  return {{"n", d.n},           {"mean", number(d.mean)}, {"sd", number(d.sd)},   {"median", number(d.median)},
          {"q1", number(d.q1)}, {"q3", number(d.q3)},     {"iqr", number(d.iqr)}, {"min", number(d.min)},
          {"max", number(d.max)}};
}

ordered_json comparison_json(const std::vector<startle::study::ItemComparison>& comparisons) {
  ordered_json items = ordered_json::object();
  for (const auto& c : comparisons) {
    ordered_json groups = ordered_json::object();
    groups[c.group_a] = descriptives_json(c.a);
    groups[c.group_b] = descriptives_json(c.b);
    ordered_json mw = {{"u", nullptr}, {"p", nullptr}};
    if (c.mann_whitney) mw = {{"u", number(c.mann_whitney->u)}, {"p", number(c.mann_whitney->p)}};
    items[c.item] = {{"groups", groups},
                     {"student", t_json(c.student)},
                     {"welch", t_json(c.welch)},
                     {"mann_whitney", mw},
                     {"cohen_d", c.cohen_d ? number(*c.cohen_d) : ordered_json(nullptr)}};
  }
  return {{"items", items}};
}

}  // namespace startle::server::study
