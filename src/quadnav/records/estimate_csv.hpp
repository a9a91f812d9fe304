#pragma once
// estimate.csv (design "Files", docs/log-format.md): one row per filter step, written by
// `quadnav estimate` and by a flight on the estimate alike.
//
//   t_s, <state>..., sigma_<state>..., nis_<kind>..., innov_<kind>[_<c>]..., innov_var_<kind>[_<c>]...,
//   <group>_valid..., status_<kind>...
//
// The states are the filter's (their names come from its model, e.g. x_m ... gyro_bias_z_rad_s);
// each measurement kind has its NIS and, per component, the innovation y = z - h(x) and its
// variance S_ii (the filter's own prediction of the measurement). Cells of a kind that did not
// update at that step are empty. Last, per state group the filter vouches for (e.g. position,
// velocity, attitude), 1 if that group of the row's estimate is valid and 0 if it is not
// (estimation/validity.hpp; docs/reliability.md, "Validity"). Then per measurement kind what became of
// the row's sample of that kind (MeasurementStatus; empty: the row had none), so that a reader sees
// the rest phases, the magnetic disturbances and every refused sample in time, not only as counts.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/io/output.hpp"

namespace quadnav::records {

/// status_<kind>: the fate of a row's sample of a kind, as the summary's counters of the kind count
/// it (accepted, rejected by the chi-square gate, rejected by a check of the sample before any
/// update, e.g. the AHRS's magnetic norm and dip tests or its motion test of the accelerometer,
/// invalid, ambiguous). The numbers are the file's: do not renumber.
enum class MeasurementStatus : int { kAccepted = 1, kRejectedByGate = 2, kRejectedByCheck = 3, kInvalid = 4, kAmbiguous = 5 };

/// A measurement kind's columns: scalar (no components) or one column per component.
struct MeasurementColumns {
  std::string name;                     // e.g. "mag", "ir_x1"
  std::vector<std::string> components;  // e.g. {"x", "y", "z"}; empty: a scalar measurement
  int dim() const { return components.empty() ? 1 : static_cast<int>(components.size()); }
};

struct EstimateSchema {
  std::vector<std::string> states;
  std::vector<MeasurementColumns> kinds;
  std::vector<std::string> validity;  // state groups with a <group>_valid column, e.g. "position"
  /// The columns in file order.
  std::vector<std::string> columns() const;
  /// Offsets of the groups in a row of columns().
  std::size_t sigma_offset() const { return 1 + states.size(); }
  std::size_t nis_offset() const { return 1 + 2 * states.size(); }
  std::size_t innovation_offset() const { return nis_offset() + kinds.size(); }
  std::size_t innovation_count() const;  // total components over the kinds
  std::size_t innovation_variance_offset() const { return innovation_offset() + innovation_count(); }
  /// First component of kind k within the innovation block.
  std::size_t component_offset(std::size_t kind) const;
  std::size_t validity_offset() const { return innovation_variance_offset() + innovation_count(); }
  std::size_t status_offset() const { return validity_offset() + validity.size(); }
  std::size_t width() const { return status_offset() + kinds.size(); }
};

/// One estimate.csv row as a flat vector (schema.columns() order; NaN = empty cell), filled by the
/// filter's runner: time, state, sigma, then per kind NIS, innovation and its variance.
class EstimateRow {
 public:
  explicit EstimateRow(const EstimateSchema& schema);
  /// Clears every cell (NaN) and sets the time.
  void start(std::uint64_t time_us);
  void set_state(const Eigen::VectorXd& x, const Eigen::MatrixXd& P);
  /// Kind k's NIS, innovation y and diagonal of S (y.size() == the kind's dim()).
  void set_measurement(std::size_t kind, double nis, const Eigen::VectorXd& y, const Eigen::VectorXd& s_diag);
  void set_nis(std::size_t kind, double nis);
  /// Group g's validity flag (the schema's validity order): 1 valid, 0 invalid.
  void set_valid(std::size_t group, bool valid);
  /// Kind k's status_<kind> cell.
  void set_status(std::size_t kind, MeasurementStatus status);
  const std::vector<double>& cells() const { return cells_; }
  const EstimateSchema& schema() const { return *schema_; }

 private:
  const EstimateSchema* schema_;
  std::vector<double> cells_;
};

/// errors.csv (`quadnav estimate --reference`): one row per scored row (those the reference has, its
/// `moving` rows where it marks them), the estimate against the reference as the run's scores see it:
///   t_s, e_<state>... (estimate - reference; empty where the reference lacks the state; Euler
///   angles wrapped), attitude_total_rad, attitude_heading_rad, attitude_inclination_rad (the BROAD
///   metric, math::attitude_error_earth), nees_attitude (the earth-frame attitude error, 3 dof),
///   nees_position (3 dof), nees and nees_dof (every state the reference has).
struct ErrorSchema {
  std::vector<std::string> states;  // the estimate's (EstimateSchema::states)
  std::vector<std::string> columns() const;
  std::size_t attitude_offset() const { return 1 + states.size(); }
  std::size_t nees_offset() const { return attitude_offset() + 3; }  // nees_attitude, nees_position, nees, nees_dof
  std::size_t width() const { return nees_offset() + 4; }
};

/// Writes estimate.csv atomically.
class EstimateCsvWriter {
 public:
  EstimateCsvWriter(const std::string& path, const EstimateSchema& schema);
  void write(const EstimateRow& row);
  void write(const std::vector<double>& cells);
  void commit() { csv_.commit(); }

 private:
  io::CsvWriter csv_;
};

}  // namespace quadnav::records
