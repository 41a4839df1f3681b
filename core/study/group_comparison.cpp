#include "core/study/group_comparison.hpp"

#include <algorithm>
#include <cctype>
#include <set>
#include <stdexcept>

namespace startle::study {

bool is_id_column_name(const std::string& name) {
  std::string lower;
  for (char c : name) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  static const std::set<std::string> ids{"id", "participant", "participant_id", "participantid", "pid",
                                         "subject", "subject_id", "respondent", "respondent_id", "token",
                                         "row", "index", "video", "video_id", "video_index", "video_position",
                                         "watched", "video_watched_at"};
  return ids.count(lower) > 0;
}

GroupedData grouped_data_from_csv(const CsvTable& table, const std::string& group_column,
                                  const std::vector<std::string>& items) {
  const auto group_index = table.column(group_column);
  if (!group_index) throw CsvError("group column '" + group_column + "' is not in the CSV header");

  std::vector<std::size_t> item_columns;
  GroupedData data;
  if (items.empty()) {
    for (std::size_t c = 0; c < table.header.size(); ++c) {
      if (c == *group_index || is_id_column_name(table.header[c])) continue;
      bool numeric = true, any = false;
      for (const auto& row : table.rows) {
        try {
          any = parse_number_cell(row[c]).has_value() || any;
        } catch (const CsvError&) {
          numeric = false;
          break;
        }
      }
      if (numeric && any) {
        item_columns.push_back(c);
        data.items.push_back(table.header[c]);
      }
    }
    if (item_columns.empty()) throw CsvError("the CSV has no numeric item column besides the group column");
  } else {
    std::set<std::string> seen;
    for (const auto& name : items) {
      const auto c = table.column(name);
      if (!c) throw CsvError("item column '" + name + "' is not in the CSV header");
      if (*c == *group_index) throw CsvError("'" + name + "' is the group column, not an item");
      if (!seen.insert(name).second) throw CsvError("item '" + name + "' is listed twice");
      item_columns.push_back(*c);
      data.items.push_back(name);
    }
  }

  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    const auto line = std::to_string(table.row_lines[r]);
    if (row[*group_index].empty()) throw CsvError("CSV line " + line + ": empty group cell in column '" + group_column + "'");
    data.group_of_row.push_back(row[*group_index]);
    std::vector<std::optional<double>> values;
    for (std::size_t i = 0; i < item_columns.size(); ++i) {
      try {
        values.push_back(parse_number_cell(row[item_columns[i]]));
      } catch (const CsvError& e) {
        throw CsvError("CSV line " + line + ", column '" + data.items[i] + "': " + e.what());
      }
    }
    data.values.push_back(std::move(values));
  }
  if (data.values.empty()) throw CsvError("the CSV has a header but no participant rows");
  return data;
}

std::vector<std::string> group_labels(const GroupedData& data) {
  std::vector<std::string> labels;
  for (const auto& g : data.group_of_row)
    if (std::find(labels.begin(), labels.end(), g) == labels.end()) labels.push_back(g);
  return labels;
}

std::vector<double> item_values(const GroupedData& data, std::size_t item, const std::string& group) {
  std::vector<double> out;
  for (std::size_t r = 0; r < data.values.size(); ++r)
    if (data.group_of_row[r] == group && data.values[r][item]) out.push_back(*data.values[r][item]);
  return out;
}

std::vector<ItemComparison> compare_groups(const GroupedData& data, const std::string& group_a,
                                           const std::string& group_b) {
  const auto labels = group_labels(data);
  for (const auto* g : {&group_a, &group_b})
    if (std::find(labels.begin(), labels.end(), *g) == labels.end())
      throw std::invalid_argument("group '" + *g + "' does not occur in the data");
  if (group_a == group_b) throw std::invalid_argument("the two groups compared must differ");

  std::vector<ItemComparison> out;
  for (std::size_t i = 0; i < data.items.size(); ++i) {
    ItemComparison c;
    c.item = data.items[i];
    c.group_a = group_a;
    c.group_b = group_b;
    const auto a = item_values(data, i, group_a), b = item_values(data, i, group_b);
    c.a = describe(a);
    c.b = describe(b);
    if (a.size() >= 2 && b.size() >= 2) {
      c.student = student_t_test(a, b);
      c.welch = welch_t_test(a, b);
      c.cohen_d = cohen_d(a, b);
    }
    if (!a.empty() && !b.empty()) c.mann_whitney = mann_whitney_u(a, b);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace startle::study
