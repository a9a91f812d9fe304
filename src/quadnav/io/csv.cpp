#include "quadnav/io/csv.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>

#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"
#include "quadnav/io/table.hpp"

namespace quadnav::io {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      out.push_back(trim(line.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
}

// The header's checks, one column at a time (read_csv and table_from_values).
void add_column(CsvTable& t, std::set<std::string>& seen, std::string_view name, std::size_t line_no) {
  if (name.empty()) throw InputError(t.file, line_no, "", "empty column name in the header");
  std::string col(name);
  if (!seen.insert(col).second) throw InputError(t.file, line_no, col, "duplicate column in the header");
  t.columns.push_back(col);
}

std::string non_finite_reason(const std::string& column, std::string_view text) {
  return "column '" + column + "': non-finite value '" + std::string(text) + "'";
}

}  // namespace

std::optional<std::size_t> CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  return std::nullopt;
}

CsvTable parse_csv(const std::string& text, const std::string& name) {
  CsvTable t;
  t.file = name;
  std::size_t pos = 0;
  std::size_t line_no = 0;
  bool have_header = false;
  std::set<std::string> seen;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    ++line_no;
    pos = end + 1;
    if (trim(line).empty()) {
      if (end == text.size()) break;
      continue;
    }
    const auto fields = split(line);
    if (!have_header) {
      for (const auto& f : fields) add_column(t, seen, f, line_no);
      have_header = true;
      continue;
    }
    if (fields.size() != t.columns.size()) {
      t.skipped.push_back({line_no, "expected " + std::to_string(t.columns.size()) + " fields, found " +
                                        std::to_string(fields.size())});
      continue;
    }
    std::vector<double> row(fields.size(), std::numeric_limits<double>::quiet_NaN());
    std::string bad;
    for (std::size_t i = 0; i < fields.size() && bad.empty(); ++i) {
      const std::string_view f = fields[i];
      if (f.empty()) continue;
      double v = 0.0;
      const char* first = f.data();
      if (*first == '+') ++first;
      const auto res = std::from_chars(first, f.data() + f.size(), v);
      if (res.ec != std::errc() || res.ptr != f.data() + f.size()) {
        bad = "column '" + t.columns[i] + "': not a number: '" + std::string(f) + "'";
      } else if (!std::isfinite(v)) {
        bad = non_finite_reason(t.columns[i], f);
      } else {
        row[i] = v;
      }
    }
    if (!bad.empty()) {
      t.skipped.push_back({line_no, bad});
      continue;
    }
    t.rows.push_back(std::move(row));
    t.row_lines.push_back(line_no);
    if (end == text.size()) break;
  }
  if (!have_header) throw InputError(name, 0, "", "the file is empty: no header line");
  return t;
}

CsvTable table_from_values(const std::string& name, const std::vector<std::string>& columns, const double* values,
                           std::size_t rows, std::ptrdiff_t row_stride, std::ptrdiff_t column_stride) {
  CsvTable t;
  t.file = name;
  std::set<std::string> seen;
  for (const auto& c : columns) add_column(t, seen, c, 1);
  t.rows.reserve(rows);
  t.row_lines.reserve(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    const double* r = values + static_cast<std::ptrdiff_t>(i) * row_stride;
    std::vector<double> row(columns.size());
    std::string bad;
    for (std::size_t j = 0; j < columns.size() && bad.empty(); ++j) {
      row[j] = r[static_cast<std::ptrdiff_t>(j) * column_stride];
      if (std::isinf(row[j])) bad = non_finite_reason(columns[j], row[j] > 0 ? "inf" : "-inf");
    }
    if (!bad.empty()) {
      t.skipped.push_back({i + 2, bad});
      continue;
    }
    t.rows.push_back(std::move(row));
    t.row_lines.push_back(i + 2);
  }
  return t;
}

CsvTable read_csv(const std::string& path) { return parse_csv(read_input_file(path, kCsvLimits), path); }

}  // namespace quadnav::io
