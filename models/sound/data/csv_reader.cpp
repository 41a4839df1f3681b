#include "models/sound/data/csv_reader.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace startle::sound::data {

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  throw std::runtime_error(file.string() + ": no column \"" + name + "\"");
}

CsvTable parse_csv(const std::string& text, const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, field_started = false;
  auto end_field = [&] {
    row.push_back(field);
    field.clear();
    field_started = false;
  };
  auto end_row = [&] {
    end_field();
    if (!(row.size() == 1 && row[0].empty())) rows.push_back(row);
    row.clear();
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
    } else if (c == '"' && !field_started) {
      quoted = true;
      field_started = true;
    } else if (c == ',') {
      end_field();
    } else if (c == '\n') {
      end_row();
    } else if (c != '\r') {
      field += c;
      field_started = true;
    }
  }
  if (quoted) throw std::runtime_error(file.string() + ": unterminated quoted field");
  if (!field.empty() || !row.empty()) end_row();
  CsvTable t;
  t.file = file;
  if (rows.empty()) throw std::runtime_error(file.string() + ": empty CSV file");
  t.header = rows.front();
  if (!t.header.empty() && t.header[0].rfind("\xEF\xBB\xBF", 0) == 0) t.header[0].erase(0, 3);  // UTF-8 BOM
  t.rows.assign(rows.begin() + 1, rows.end());
  return t;
}

CsvTable read_csv(const std::filesystem::path& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot read (" + ec.message() + ")");
  if (size > (64u << 20)) throw std::runtime_error(file.string() + ": CSV larger than 64 MB");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_csv(s.str(), file);
}

}  // namespace startle::sound::data
