#pragma once
// Internal to records/: reading 3-vector column groups and row times out of a CSV table.

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/io/csv.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::records::detail {

inline std::array<std::optional<std::size_t>, 3> columns3(const io::CsvTable& t, const std::string& a,
                                                          const std::string& b, const std::string& c) {
  return {t.column(a), t.column(b), t.column(c)};
}

/// A 3-vector group: all three cells present -> the value; none -> empty; some -> empty, and
/// `partial` counts it (a group is never half-used).
inline std::optional<Eigen::Vector3d> group(const std::vector<double>& row,
                                            const std::array<std::optional<std::size_t>, 3>& c,
                                            std::uint64_t& partial) {
  if (!c[0] || !c[1] || !c[2]) return std::nullopt;
  const double a = row[*c[0]], b = row[*c[1]], d = row[*c[2]];
  const int present = !std::isnan(a) + !std::isnan(b) + !std::isnan(d);
  if (present == 3) return Eigen::Vector3d(a, b, d);
  if (present > 0) ++partial;
  return std::nullopt;
}

/// The first of `cols` whose value is larger in magnitude than `limit`, or std::nullopt (an empty
/// cell, NaN, never is).
template <std::size_t N>
inline std::optional<std::size_t> beyond_limit(const std::vector<double>& row,
                                               const std::array<std::optional<std::size_t>, N>& cols, double limit) {
  for (const auto& c : cols) {
    if (c && std::abs(row[*c]) > limit) return *c;
  }
  return std::nullopt;
}

/// The skipped row's reason for a value beyond its limit: names the column, the value and the limit.
inline std::string beyond_limit_reason(const io::CsvTable& t, const std::vector<double>& row, std::size_t col,
                                       double limit) {
  return "column '" + t.columns[col] + "': " + io::format_double(row[col]) + " beyond the limit +-" +
         io::format_double(limit) + " (docs/log-format.md, \"Value limits\")";
}

/// Why a row's t_s cannot be used (nullptr if it can): missing, negative, beyond
/// math::kMaxTime_s (it would leave the microsecond range, never wrapped), or not after `last_us`.
inline const char* bad_time(double t_s, const std::optional<std::uint64_t>& last_us) {
  if (std::isnan(t_s)) return "t_s missing";
  if (t_s < 0.0) return "t_s negative";
  if (t_s > math::kMaxTime_s) return "t_s too large";
  if (last_us && math::to_microseconds(t_s) <= *last_us) return "t_s not increasing";
  return nullptr;
}

}  // namespace quadnav::records::detail
