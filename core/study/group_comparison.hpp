// Compares two groups of participants item by item (the paper's Table 3): descriptives per
// group, Student's and Welch's t-tests, Cohen's d and Mann–Whitney U, from a CSV-like table
// with one row per participant, one column per item and a group column.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "core/study/csv_table.hpp"
#include "core/study/descriptives.hpp"
#include "core/study/mann_whitney.hpp"
#include "core/study/t_test.hpp"

namespace startle::study {

struct GroupedData {
  std::vector<std::string> items;
  std::vector<std::string> group_of_row;                   // one label per participant
  std::vector<std::vector<std::optional<double>>> values;  // [row][item]; nullopt = missing
};

// Column names treated as participant identifiers or as the study export's video columns
// (video_id, video_position, watched …), never as items (compared case-insensitively).
bool is_id_column_name(const std::string& name);

// Picks the group column and the items (all numeric non-id columns when `items` is empty).
// Throws CsvError for an unknown column, a non-numeric value in an item column (naming the
// line), a row without a group, or when no item column remains.
GroupedData grouped_data_from_csv(const CsvTable& table, const std::string& group_column,
                                  const std::vector<std::string>& items = {});

// Group labels in order of first appearance.
std::vector<std::string> group_labels(const GroupedData& data);

struct ItemComparison {
  std::string item;
  std::string group_a, group_b;
  Descriptives a, b;
  std::optional<TTestResult> student;  // absent when a group has fewer than 2 answers
  std::optional<TTestResult> welch;
  std::optional<MannWhitneyResult> mann_whitney;  // absent when a group has no answer
  std::optional<double> cohen_d;
};

std::vector<double> item_values(const GroupedData& data, std::size_t item, const std::string& group);

// Differences are a − b. Throws std::invalid_argument for an unknown group label.
std::vector<ItemComparison> compare_groups(const GroupedData& data, const std::string& group_a,
                                           const std::string& group_b);

}  // namespace startle::study
