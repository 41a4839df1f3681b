// A small RFC 4180 CSV reader (quoted fields, doubled quotes, CRLF) for dataset metadata files.
#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace startle::sound::data {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  // Column index by name; throws std::runtime_error naming the file when absent.
  std::size_t column(const std::string& name) const;
  std::filesystem::path file;
};

// Throws std::runtime_error on an unreadable file, an unterminated quote or a file over 64 MB.
CsvTable read_csv(const std::filesystem::path& file);
CsvTable parse_csv(const std::string& text, const std::filesystem::path& file_for_errors = {});

}  // namespace startle::sound::data
