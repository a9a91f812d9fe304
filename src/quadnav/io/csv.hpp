#pragma once
// Reading numeric CSV tables (sensors.csv, truth.csv, reference.csv ...). An empty cell is a
// missing value (NaN in the table). A row that cannot be trusted — wrong number of fields, text
// or a literal NaN/Inf in a cell — is skipped and reported with its line, never guessed at.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace quadnav::io {

struct SkippedRow {
  std::size_t line{0};  // 1-based line in the file
  std::string reason;
};

struct CsvTable {
  std::string file;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // NaN = empty cell
  std::vector<std::size_t> row_lines;     // 1-based file line of each kept row
  std::vector<SkippedRow> skipped;

  /// Index of a column, or std::nullopt.
  std::optional<std::size_t> column(const std::string& name) const;
};

/// Reads a CSV file with a header line. Throws InputError if the file cannot be read or the
/// header is missing/empty or has duplicate names. Bad data rows are skipped and listed.
CsvTable read_csv(const std::string& path);
/// Same, from text (for tests); `name` stands in for the file name in messages.
CsvTable parse_csv(const std::string& text, const std::string& name);

}  // namespace quadnav::io
