// A small RFC 4180 CSV reader for imported study data: a header row, then one row per
// participant. Malformed input (unterminated quotes, ragged rows, duplicate or empty header
// names, oversized files) throws CsvError naming the line.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace startle::study {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each row has header.size() cells
  std::vector<std::size_t> row_lines;          // 1-based source line where each row starts

  // Column index by exact name; nullopt when absent.
  std::optional<std::size_t> column(const std::string& name) const;
};

struct CsvLimits {
  std::size_t max_bytes = 64u << 20;
  std::size_t max_columns = 4096;
};

// Parses CSV text (comma-separated, "" escapes inside quotes, LF or CRLF, optional UTF-8 BOM;
// unquoted cells are trimmed of surrounding spaces; blank lines are skipped).
CsvTable parse_csv(const std::string& text, const CsvLimits& limits = {});
CsvTable read_csv(const std::filesystem::path& file, const CsvLimits& limits = {});

// Quotes a cell for writing when it needs it.
std::string csv_escape(const std::string& cell);

// A numeric cell: nullopt for an empty cell; CsvError for anything that is not a finite number.
std::optional<double> parse_number_cell(const std::string& cell);

}  // namespace startle::study
