#pragma once
// A numeric table from values held in memory instead of a CSV file (the Python module's arrays,
// python/): the same CsvTable, with read_csv's checks, so that every reader of a table
// (records::parse_sensor_log, records::parse_reference_log) treats it as it treats a file.

#include <cstddef>
#include <string>
#include <vector>

#include "quadnav/io/csv.hpp"

namespace quadnav::io {

/// The table of `rows` rows of `columns.size()` values; value (i, j) is values[i * row_stride +
/// j * column_stride] (strides in doubles). `name` stands in for the file name in messages, and row
/// i is line i + 2, the line it would have in the CSV file (header on line 1). As read_csv: an empty
/// or duplicate column name is an InputError; a row with an infinite value is skipped with read_csv's
/// reason; NaN is an empty cell.
CsvTable table_from_values(const std::string& name, const std::vector<std::string>& columns, const double* values,
                           std::size_t rows, std::ptrdiff_t row_stride, std::ptrdiff_t column_stride);

}  // namespace quadnav::io
