#include "core/study/csv_table.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace startle::study {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::optional<std::size_t> CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  return std::nullopt;
}

CsvTable parse_csv(const std::string& input, const CsvLimits& limits) {
  if (input.size() > limits.max_bytes)
    throw CsvError("CSV is " + std::to_string(input.size()) + " bytes, more than the limit of " +
                   std::to_string(limits.max_bytes));
  std::string_view text(input);
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);

  std::vector<std::vector<std::string>> records;
  std::vector<std::size_t> record_lines;
  std::vector<std::string> record;
  std::string cell;
  bool quoted_cell = false;  // the current cell was quoted (so it is not trimmed)
  bool in_quotes = false;
  bool after_quote = false;  // a closing quote was seen; only a separator may follow
  std::size_t line = 1, record_line = 1, quote_line = 0;

  auto end_cell = [&] {
    record.push_back(quoted_cell ? cell : trim(cell));
    cell.clear();
    quoted_cell = false;
    after_quote = false;
    if (record.size() > limits.max_columns)
      throw CsvError("CSV line " + std::to_string(record_line) + ": more than " + std::to_string(limits.max_columns) +
                     " columns");
  };
  auto end_record = [&] {
    end_cell();
    const bool blank = record.size() == 1 && record[0].empty();
    if (!blank) {
      records.push_back(std::move(record));
      record_lines.push_back(record_line);
    }
    record.clear();
  };

  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          cell += '"';
          ++i;
        } else {
          in_quotes = false;
          after_quote = true;
        }
      } else {
        if (c == '\n') ++line;
        cell += c;
      }
      continue;
    }
    if (c == ',') {
      end_cell();
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      end_record();
      ++line;
      record_line = line;
    } else if (c == '"') {
      if (!trim(cell).empty() || after_quote)
        throw CsvError("CSV line " + std::to_string(line) + ": a quote inside an unquoted cell (quote the whole cell and double inner quotes)");
      cell.clear();
      in_quotes = true;
      quoted_cell = true;
      quote_line = line;
    } else if (after_quote) {
      if (c != ' ' && c != '\t')
        throw CsvError("CSV line " + std::to_string(line) + ": text after a closing quote");
    } else if (c == '\0') {
      throw CsvError("CSV line " + std::to_string(line) + ": NUL byte (is this a binary file?)");
    } else {
      cell += c;
    }
  }
  if (in_quotes) throw CsvError("CSV: unterminated quoted cell starting on line " + std::to_string(quote_line));
  if (!cell.empty() || quoted_cell || !record.empty()) end_record();

  if (records.empty()) throw CsvError("CSV is empty: expected a header row");
  CsvTable table;
  table.header = std::move(records.front());
  std::set<std::string> seen;
  for (std::size_t i = 0; i < table.header.size(); ++i) {
    if (table.header[i].empty()) throw CsvError("CSV header: column " + std::to_string(i + 1) + " has no name");
    if (!seen.insert(table.header[i]).second) throw CsvError("CSV header: duplicate column name '" + table.header[i] + "'");
  }
  for (std::size_t r = 1; r < records.size(); ++r) {
    if (records[r].size() != table.header.size())
      throw CsvError("CSV line " + std::to_string(record_lines[r]) + ": " + std::to_string(records[r].size()) +
                     " cells, but the header has " + std::to_string(table.header.size()) + " columns");
    table.rows.push_back(std::move(records[r]));
    table.row_lines.push_back(record_lines[r]);
  }
  return table;
}

CsvTable read_csv(const std::filesystem::path& file, const CsvLimits& limits) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw CsvError("cannot read CSV " + file.string() + ": not a file");
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw CsvError("cannot read CSV " + file.string() + ": " + ec.message());
  if (size > limits.max_bytes)
    throw CsvError("CSV " + file.string() + " is " + std::to_string(size) + " bytes, more than the limit of " +
                   std::to_string(limits.max_bytes));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CsvError("cannot open CSV " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  try {
    return parse_csv(s.str(), limits);
  } catch (const CsvError& e) {
    throw CsvError(file.string() + ": " + e.what());
  }
}

std::string csv_escape(const std::string& cell) {
  if (cell.find_first_of(",\"\r\n") == std::string::npos && cell == trim(cell)) return cell;
  std::string out = "\"";
  for (char c : cell) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::optional<double> parse_number_cell(const std::string& cell) {
  if (cell.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end == cell.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw CsvError("'" + cell + "' is not a number");
  return v;
}

}  // namespace startle::study
