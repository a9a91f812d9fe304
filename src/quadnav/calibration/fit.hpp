#pragma once
// The math of `quadnav fit ir|mag-throttle|inclination|room`: the calibration constants a user
// measures on their own vehicle (9-1, App. C, 5-3-3, 10-2).
//
//   fit_ir_curve            (raw counts, distance) pairs -> a, b of (9-1) d = a / IR + b
//   fit_throttle_polynomial throttle sweep -> per-axis [c2, c1, c0] of the App. C polynomials
//   fit_inclination         static, level magnetometer samples -> i = asin(M_z) (5-3-3)
//   fit_room                static measurement square to a wall -> x/y/z_room, psi_room (10-2)
//
// Bad input (too few or degenerate samples) is an io::InputError naming what was wrong.

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::calibration {

// ---------------------------------------------------------------------------------------------
// IR curve (9-1).

struct IrPair {
  double raw_counts{0.0};
  double distance_m{0.0};  // from the sensor's face (its mounting point), measured
  std::size_t line{0};     // source line for messages (0 if none)
};

enum class IrFitMethod {
  kLinearInverse,          // 9-1-4 as printed: ordinary least squares of d on 1/IR ("a linear
                           // relationship between the inverse of the measurement and the
                           // measurement in meters"). Biased when the counts are noisy
                           // (docs/calibration.md): kept to reproduce the thesis.
  kWeightedLinearInverse,  // the same line, each pair weighted by IR^4 (the variance of a / IR
                           // for count noise is a^2 sigma^2 / IR^4)
  kNonlinearCounts,        // least squares in counts, IR = a / (d - b) (the noise is in the counts,
                           // the distances are set by hand); started from the weighted line
};

struct IrFitResult {
  IrCurve curve;
  IrFitMethod method{IrFitMethod::kNonlinearCounts};
  std::size_t pairs{0};
  int iterations{0};
  double rms_residual_m{0.0};       // d - (a / IR + b)
  double max_abs_residual_m{0.0};
  double rms_residual_counts{0.0};  // IR - a / (d - b)
};

/// d IR / d(a, b) of the inverse curve IR = a / (d - b): [1 / (d - b), a / (d - b)^2] (the
/// Jacobian of the nonlinear fit; precondition d > b).
Eigen::Vector2d ir_counts_jacobian(const IrCurve& curve, double distance_m);

/// Throws io::InputError if fewer than 3 pairs, a raw count <= 0 or a non-finite value, fewer
/// than 2 distinct distances, or the fit puts the pole b at or beyond the nearest distance.
IrFitResult fit_ir_curve(std::span<const IrPair> pairs, IrFitMethod method = IrFitMethod::kNonlinearCounts);

/// Pairs from a CSV table with the given columns (rows with an empty cell in either are skipped).
/// Throws io::InputError if a column is missing.
std::vector<IrPair> ir_pairs_from_table(const io::CsvTable& table, const std::string& raw_column = "raw_counts",
                                        const std::string& distance_column = "distance_m");

// ---------------------------------------------------------------------------------------------
// Magnetometer throttle polynomial (9-1-3, App. C).

struct ThrottleSample {
  double throttle{0.0};                  // u in [0, 1]
  std::array<double, 3> mag_counts{};   // raw magnetometer counts
};

struct ThrottleFitOptions {
  /// The undisturbed field in counts (e.g. measured with the motors disconnected). Without it,
  /// the mean of the samples with throttle <= baseline_max_throttle is used, and c0 then comes
  /// out ~0 (the zero-throttle offset is not observable against its own baseline).
  std::optional<std::array<double, 3>> baseline_counts;
  double baseline_max_throttle{0.02};
};

struct ThrottleFitResult {
  std::array<std::array<double, 3>, 3> poly_counts{};  // per axis [c2, c1, c0]
  std::array<double, 3> baseline_counts{};
  std::array<double, 3> rms_residual_counts{};
  std::size_t samples{0};
  std::size_t baseline_samples{0};
  double throttle_min{0.0};
  double throttle_max{0.0};
};

/// Per-axis quadratic least squares of (m - baseline) on u. The vehicle must hold one attitude
/// during the sweep. Throws io::InputError for fewer than 3 distinct throttle values, a throttle
/// span below 0.2, or no baseline samples.
ThrottleFitResult fit_throttle_polynomial(std::span<const ThrottleSample> samples,
                                          const ThrottleFitOptions& options = {});

/// (throttle, counts) from a raw log: every pack with a valid magnetometer triad and a valid
/// throttle reading at most magnetometer.throttle_max_age_s old.
std::vector<ThrottleSample> throttle_sweep_from_raw(const RawLog& log, const CalibrationConfig& config);

// ---------------------------------------------------------------------------------------------
// Magnetic inclination (5-3-3).

struct InclinationResult {
  double inclination_rad{0.0};  // positive = field points down
  double spread_rad{0.0};       // standard deviation of the per-sample asin(M_z)
  std::size_t samples{0};
};

/// i = asin(M_z) of the mean normalised field (5-3-3: "holding the magnetometer static and
/// horizontal using the average over a number of measurements"); with a known tilt the field is
/// first rotated into the level frame. Throws io::InputError without samples.
InclinationResult fit_inclination(std::span<const Eigen::Vector3d> mag_body, double roll_rad = 0.0,
                                  double pitch_rad = 0.0);
/// The same from calibrated rows (their mag_*_norm cells).
InclinationResult fit_inclination(const std::vector<records::SensorSample>& rows, double roll_rad = 0.0, double pitch_rad = 0.0);

// ---------------------------------------------------------------------------------------------
// Room size and heading from a static measurement square to a wall (10-2).

struct RoomFitOptions {
  /// Heading of the body x axis in the room frame: a multiple of 90 deg (square to a wall).
  double vehicle_psi_rad{0.0};
  /// d of (5-7); 5-3-3: "zero is a good approximation for our location".
  double declination_rad{0.0};
  /// Distance between the origins of the two sensors of the X, Y and Z pairs, added to the sum of
  /// their ranges: 2 x the App. C offsets for ranges from the sensors, 0 when the ranges already
  /// carry the lever arm (ir.lever_arm_correction).
  std::array<double, 3> spacing_m{0.08, 0.08, 0.02};
  /// Take roll and pitch from the mean specific force (8-1) and project the ranges (5-10);
  /// false: level.
  bool tilt_from_accelerometer{true};
};

/// Spacing from the config's offsets and lever-arm setting.
RoomFitOptions room_fit_options(const CalibrationConfig& config);

struct RoomFitResult {
  std::optional<double> x_room_m;  // nullopt when a sensor of the pair has no sample
  std::optional<double> y_room_m;
  std::optional<double> z_room_m;  // needs the upward sensor (ir_z2_m): none on the real vehicle
  double psi_room_rad{0.0};
  double roll_rad{0.0};
  double pitch_rad{0.0};
  std::array<double, kIrChannelCount> ir_mean_m{};  // NaN without samples
  std::array<std::size_t, kIrChannelCount> ir_samples{};
  std::size_t mag_samples{0};
  std::size_t acc_samples{0};
};

/// Wall-to-wall = (range_1 + range_2 + spacing) x the ray's direction cosine on the wall normal
/// (cos theta for X, cos phi for Y, cos phi cos theta for Z, (5-10)); psi_room from the
/// tilt-compensated magnetic heading h of the body x axis: psi_room = h - psi_vehicle + d
/// (docs/conventions: the magnetic heading is psi + psi_room - d). Throws io::InputError
/// without magnetometer samples or for a vehicle heading that is not a multiple of 90 deg.
RoomFitResult fit_room(const std::vector<records::SensorSample>& rows, const RoomFitOptions& options = {});

// ---------------------------------------------------------------------------------------------
// From a raw log, for the command line: calibrate(log, config), then fit over the rows of the
// static segment (all rows in static_segment.mode none).

/// The tilt is the configured static_segment roll/pitch.
InclinationResult fit_inclination_from_raw(const RawLog& log, const CalibrationConfig& config);
/// Spacing from room_fit_options(config); the vehicle's heading and the declination as given.
RoomFitResult fit_room_from_raw(const RawLog& log, const CalibrationConfig& config, double vehicle_psi_rad,
                                double declination_rad = 0.0);

// The keys of configs/calibration.yaml a fit determines, as YAML text to paste into a file.
std::string ir_fit_yaml(const IrFitResult& fit, IrType type);
std::string throttle_fit_yaml(const ThrottleFitResult& fit);
std::string room_fit_yaml(const RoomFitResult& fit);

}  // namespace quadnav::calibration
