#pragma once
// A log's records as numeric tables held in memory (column names + rows of doubles, NaN = empty
// cell) instead of files: what a caller holding arrays, the Python module (python/), hands the
// readers and gets back from the records. The cells are those the CSV writers print and the
// readers read, so a table and the file of the same log give the same records bit for bit.

#include <vector>

#include "quadnav/io/csv.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

namespace quadnav::records {

/// Appends the sample's cells in `columns.names()` order (t_s first; NaN where it has no value).
void append_cells(const SensorSample& sample, const SensorColumns& columns, std::vector<double>& out);
/// Appends the row's cells in `columns.names()` order (t_s first; NaN where it has no value).
void append_cells(const ReferenceRow& row, const ReferenceColumns& columns, std::vector<double>& out);

/// A reference log from a table (read_reference_log's checks and errors; the table's file names it).
ReferenceLog parse_reference_log(const io::CsvTable& table);

}  // namespace quadnav::records
