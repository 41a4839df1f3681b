// `startle analyze --csv FILE --group COLUMN [--items Q1,Q2,…] [--groups A,B] [--json]`:
// compares two groups of participants item by item (descriptives, Student's and Welch's t,
// Mann–Whitney U, Cohen's d), as in the paper's Table 3.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "core/study/csv_table.hpp"
#include "core/study/group_comparison.hpp"
#include "server/cli/command_registry.hpp"
#include "server/study/analysis_json.hpp"

namespace {

struct AnalyzeOptions {
  std::string csv;
  std::string group;
  std::vector<std::string> items;
  std::vector<std::string> groups;
  bool json = false;
};

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void print_table(const std::vector<startle::study::ItemComparison>& comparisons) {
  if (comparisons.empty()) return;
  const auto& first = comparisons.front();
  std::printf("%-12s %-22s %-22s %8s %8s %8s %8s %8s\n", "item", (first.group_a + " mean (SD)").c_str(),
              (first.group_b + " mean (SD)").c_str(), "t", "p", "welch p", "MW p", "d");
  for (const auto& c : comparisons) {
    const std::string a = fixed(c.a.mean, 3) + " (" + fixed(c.a.sd, 3) + ") n=" + std::to_string(c.a.n);
    const std::string b = fixed(c.b.mean, 3) + " (" + fixed(c.b.sd, 3) + ") n=" + std::to_string(c.b.n);
    const double t = c.student ? c.student->t : NAN, p = c.student ? c.student->p : NAN;
    const std::string mark = std::isfinite(p) && p < 0.05 ? " *" : "";
    std::printf("%-12s %-22s %-22s %8s %8s %8s %8s %8s%s\n", c.item.c_str(), a.c_str(), b.c_str(), fixed(t, 3).c_str(),
                fixed(p, 4).c_str(), fixed(c.welch ? c.welch->p : NAN, 4).c_str(),
                fixed(c.mann_whitney ? c.mann_whitney->p : NAN, 4).c_str(), fixed(c.cohen_d.value_or(NAN), 3).c_str(),
                mark.c_str());
  }
  std::printf("(* Student's p < 0.05; differences are %s − %s)\n", first.group_a.c_str(), first.group_b.c_str());
}

int analyze(const AnalyzeOptions& o) {
  using namespace startle::study;
  const auto table = read_csv(o.csv);
  const auto data = grouped_data_from_csv(table, o.group, o.items);
  std::vector<std::string> compared = o.groups;
  if (compared.empty()) {
    compared = group_labels(data);
    if (compared.size() != 2) {
      std::string found;
      for (const auto& g : compared) found += (found.empty() ? "" : ", ") + g;
      throw std::runtime_error("column '" + o.group + "' has " + std::to_string(compared.size()) +
                               " groups (" + found + "); the tests compare two: choose them with --groups A,B");
    }
  }
  if (compared.size() != 2) throw startle::cli::UsageError("--groups takes exactly two labels, e.g. --groups expert,non-expert");
  const auto comparisons = compare_groups(data, compared[0], compared[1]);
  if (o.json) {
    std::cout << startle::server::study::comparison_json(comparisons).dump() << std::endl;
  } else {
    print_table(comparisons);
  }
  return 0;
}

startle::cli::CommandRegistration registration{
    {"", "analyze", "Compare two groups of questionnaire answers from a CSV (t-tests, Mann-Whitney U)",
     [](CLI::App& app) {
       auto o = std::make_shared<AnalyzeOptions>();
       app.add_option("--csv", o->csv, "CSV file: one row per participant, one column per item, a group column")
           ->required();
       app.add_option("--group", o->group, "name of the group column")->required();
       app.add_option("--items", o->items, "item columns to analyse (default: every numeric non-id column)")
           ->delimiter(',');
       app.add_option("--groups", o->groups, "the two groups to compare, in order (default: the two in the file)")
           ->delimiter(',');
       startle::cli::add_json_flag(app, o->json);
       return [o] { return analyze(*o); };
     }}};

}  // namespace
