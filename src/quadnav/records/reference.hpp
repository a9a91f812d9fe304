#pragma once
// truth.csv (simulation) and reference.csv (real data: motion capture, another estimator) — the
// truth/reference record, its column schema, reader and writer (design "Files",
// docs/log-format.md). Every group is optional: a reference may give only the attitude.
//
//   t_s, x_m y_m z_m, u_m_s v_m_s w_m_s, phi_rad theta_rad psi_rad, p_rad_s q_rad_s r_rad_s,
//   qw qx qy qz, vn_m_s ve_m_s vd_m_s, gyro_bias_{x,y,z}_rad_s, acc_bias_{x,y,z}_m_s2,
//   omega_{1..4}_rad_s, moving

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/io/csv.hpp"
#include "quadnav/io/output.hpp"

namespace quadnav::records {

struct ReferenceRow {
  std::uint64_t time_us{0};
  std::size_t line{0};  // 1-based file line it was read from; 0 when not read from a file
  std::optional<Eigen::Vector3d> position_ned_m;
  std::optional<Eigen::Vector3d> velocity_body_m_s;
  std::optional<Eigen::Vector3d> euler_rad;          // phi, theta, psi (3-2-1)
  std::optional<Eigen::Vector3d> rate_body_rad_s;
  std::optional<Eigen::Quaterniond> q_ned_body;      // read: from qw..qz, else from the Euler angles
  std::optional<Eigen::Vector3d> velocity_ned_m_s;
  std::optional<Eigen::Vector3d> gyro_bias_rad_s;    // simulation: the sensors' true biases
  std::optional<Eigen::Vector3d> acc_bias_m_s2;
  std::optional<Eigen::Vector4d> rotor_speed_rad_s;  // simulation: rotors 1..4
  std::optional<bool> moving;                        // BROAD: only moving rows are scored
};

/// Largest magnitude of a value a reference row may hold (metres, m/s, rad, rad/s, ...;
/// docs/log-format.md, "Value limits"): a row with more is skipped with its line, never scored.
inline constexpr double kMaxReferenceValue = 1e6;

struct ReferenceLog {
  std::string file;
  std::vector<ReferenceRow> rows;        // increasing time
  std::vector<io::SkippedRow> skipped;   // unreadable rows and rows with an unusable time
  /// The row at time_us within tolerance_us, or nullptr.
  const ReferenceRow* at(std::uint64_t time_us, std::uint64_t tolerance_us = 1000) const;
};

/// Reads a truth.csv or reference.csv (also an estimate.csv, whose state columns carry the same
/// names). Throws io::InputError when t_s is missing or no usable row remains.
ReferenceLog read_reference_log(const std::string& path);

/// Which groups a written truth.csv has.
struct ReferenceColumns {
  bool position{true}, velocity_body{true}, euler{true}, rate_body{true}, quaternion{true},
      velocity_ned{true}, gyro_bias{true}, acc_bias{true}, rotor_speed{true}, moving{false};
  std::vector<std::string> names() const;  // schema order, t_s first
};

/// Writes truth.csv / reference.csv atomically; a group absent from a row is an empty cell.
class ReferenceCsvWriter {
 public:
  ReferenceCsvWriter(const std::string& path, const ReferenceColumns& columns = {});
  void write(const ReferenceRow& row);
  void commit() { csv_.commit(); }

 private:
  ReferenceColumns columns_;
  io::CsvWriter csv_;
  std::vector<double> cells_;
};

}  // namespace quadnav::records
