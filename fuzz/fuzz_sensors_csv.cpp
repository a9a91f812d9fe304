// libFuzzer target: arbitrary bytes -> io::parse_csv (from memory, no disk) -> records::parse_sensor_log.
// An io::InputError is the expected answer to a bad file; anything else (another exception, a
// crash, a sanitizer report, a broken invariant) is a finding:
//  - the table: every kept row has one cell per column, each finite or NaN (empty); kept and
//    skipped lines are distinct, rising and inside the text;
//  - the log: times strictly rise and are the row's t_s in whole microseconds; every value is
//    finite and inside records::SensorValueLimits; each row points at a kept table line; counts
//    add up.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <set>
#include <string>

#include "fuzz_check.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

namespace {

using quadnav::io::CsvTable;
using quadnav::records::SensorLog;

void check_table(const CsvTable& t, const std::string& text) {
  const std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  QUADNAV_FUZZ_CHECK(!t.columns.empty());
  QUADNAV_FUZZ_CHECK(t.rows.size() == t.row_lines.size());
  std::set<std::size_t> used;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    QUADNAV_FUZZ_CHECK(t.rows[k].size() == t.columns.size());
    for (const double v : t.rows[k]) QUADNAV_FUZZ_CHECK(std::isnan(v) || std::isfinite(v));
    QUADNAV_FUZZ_CHECK(t.row_lines[k] >= 2 && t.row_lines[k] <= lines);
    if (k > 0) QUADNAV_FUZZ_CHECK(t.row_lines[k] > t.row_lines[k - 1]);
    QUADNAV_FUZZ_CHECK(used.insert(t.row_lines[k]).second);
  }
  for (std::size_t k = 0; k < t.skipped.size(); ++k) {
    QUADNAV_FUZZ_CHECK(t.skipped[k].line >= 2 && t.skipped[k].line <= lines);
    QUADNAV_FUZZ_CHECK(!t.skipped[k].reason.empty());
    QUADNAV_FUZZ_CHECK(used.insert(t.skipped[k].line).second);
  }
}

void check_log(const SensorLog& log, const CsvTable& t) {
  QUADNAV_FUZZ_CHECK(!log.rows.empty());
  QUADNAV_FUZZ_CHECK(log.skipped_unparsable == t.skipped.size());
  QUADNAV_FUZZ_CHECK(log.skipped.size() == log.skipped_unparsable + log.skipped_time + log.skipped_out_of_range);
  QUADNAV_FUZZ_CHECK(log.rows.size() + log.skipped_time + log.skipped_out_of_range == t.rows.size());
  const std::size_t tcol = *t.column("t_s");
  std::size_t k = 0;  // index into the table's kept rows
  bool any_gyro = false;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const auto& r = log.rows[i];
    if (i > 0) QUADNAV_FUZZ_CHECK(r.time_us > log.rows[i - 1].time_us);
    while (k < t.row_lines.size() && t.row_lines[k] != r.line) ++k;
    QUADNAV_FUZZ_CHECK(k < t.row_lines.size());
    const double t_s = t.rows[k][tcol];
    QUADNAV_FUZZ_CHECK(std::isfinite(t_s) && t_s >= 0.0);
    // The time is the row's t_s, to the microsecond (and relative rounding of huge values).
    const double back_s = static_cast<double>(r.time_us) * 1e-6;
    QUADNAV_FUZZ_CHECK(std::abs(back_s - t_s) <= 0.5e-6 + 1e-15 * t_s);
    using Limits = quadnav::records::SensorValueLimits;
    if (r.gyro_rad_s) {
      any_gyro = true;
      QUADNAV_FUZZ_CHECK(r.gyro_rad_s->allFinite() && r.gyro_rad_s->cwiseAbs().maxCoeff() <= Limits::kGyro_rad_s);
    }
    if (r.acc_m_s2) QUADNAV_FUZZ_CHECK(r.acc_m_s2->allFinite() && r.acc_m_s2->cwiseAbs().maxCoeff() <= Limits::kAcc_m_s2);
    if (r.mag) QUADNAV_FUZZ_CHECK(r.mag->allFinite() && r.mag->cwiseAbs().maxCoeff() <= Limits::kMag);
    for (std::size_t c = 0; c < r.ir_m.size(); ++c) {
      if (r.ir_m[c]) {
        QUADNAV_FUZZ_CHECK(log.columns.ir[c]);
        QUADNAV_FUZZ_CHECK(std::isfinite(*r.ir_m[c]) && std::abs(*r.ir_m[c]) <= Limits::kIr_m);
      }
    }
  }
  QUADNAV_FUZZ_CHECK(any_gyro);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  CsvTable table;
  try {
    table = quadnav::io::parse_csv(text, "fuzz.csv");
  } catch (const quadnav::io::InputError&) {
    return 0;
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("std::exception (parse_csv)", e.what());
  }
  check_table(table, text);
  try {
    const SensorLog log = quadnav::records::parse_sensor_log(table);
    check_log(log, table);
  } catch (const quadnav::io::InputError&) {
    return 0;
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("std::exception (parse_sensor_log)", e.what());
  }
  return 0;
}
