#pragma once
// The full navigation filter (6-4): NavModel in the EKF engine, gyro and accelerometer as inputs,
// the magnetometer and any subset of the six IR ranges as measurements, each applied as it
// arrives. Setup (world) and tuning are const inputs apart from the estimate.

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <variant>

#include <Eigen/Core>

#include <Eigen/Geometry>

#include "quadnav/estimation/ekf.hpp"
#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/measurements/error_state_ir_range.hpp"
#include "quadnav/estimation/measurements/error_state_mag.hpp"
#include "quadnav/estimation/measurements/ir_range.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/nav_mekf_model.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/estimation/ukf.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

/// Measurement kinds of the full filter: the magnetometer, then X1, X2, Y1, Y2, Z1, Z2.
enum FullMeasurementKind : int {
  kFullMag = 0, kFullIrX1, kFullIrX2, kFullIrY1, kFullIrY2, kFullIrZ1, kFullIrZ2, kFullKinds
};
constexpr int ir_kind(int sensor_index) { return kFullIrX1 + sensor_index; }

struct FullSetup {
  double gravity_m_s2{9.806};                          // App. A-1
  math::Room room{};                                   // App. A-2: 4 x 4 x 4 m, psi_room 0
  double mag_inclination_rad{math::deg_to_rad(0.0)};   // App. A-2 as printed (see docs)
  double mag_declination_rad{math::deg_to_rad(60.0)};  // App. A-2 as printed
  std::optional<Eigen::Vector3d> mag_reference_ned{};  // overrides the two angles when set
  std::array<Eigen::Vector3d, math::kIrSensorCount> ir_offsets_body_m{     // App. C: 0.04 m / 0.01 m along the axis
      math::ir_default_offset_body_m(math::IrSensor::kX1),
      math::ir_default_offset_body_m(math::IrSensor::kX2),
      math::ir_default_offset_body_m(math::IrSensor::kY1),
      math::ir_default_offset_body_m(math::IrSensor::kY2),
      math::ir_default_offset_body_m(math::IrSensor::kZ1),
      math::ir_default_offset_body_m(math::IrSensor::kZ2)};
  Eigen::Vector3d reference_ned() const;
};

/// IMU fault handling of FullFilter::predict_guarded (docs/reliability.md, "Faults"). A sample
/// with an axis at the sensor's full scale is clipped: the truth lies beyond it by an unknown
/// amount, so the sample is integrated (the limit is the nearest value known) with the process
/// noise of that axis raised to clipped_*_var for as long as it is held. An IMU gap (the held
/// sample older than gap_periods nominal periods) is predicted across with the held sample and
/// Q multiplied by gap_q_scale; a non-finite IMU sample is dropped (the last good one held).
struct ImuGuardConfig {
  bool enabled{true};
  double gyro_limit_rad_s{math::deg_to_rad(500.0)};  // IDG-300 full scale
  double acc_limit_m_s2{3.0 * 9.806};                // ADXL330 full scale (+-3 g)
  double limit_fraction{0.999};   // |value| >= fraction * limit counts as clipped
  double clipped_gyro_var{1.0};   // [(rad/s)^2] Q (as H-1's, per q_sample_period_s) of a clipped axis
  double clipped_acc_var{25.0};   // [(m/s^2)^2]
  double nominal_period_s{0.0};   // IMU period [s]; 0: set by the caller (replay: from the log), else A-1's 0.01
  double gap_periods{5.0};        // gap: held sample older than this many periods
  double gap_q_scale{10.0};       // Q factor while predicting across a gap
  // A sample with an axis beyond reject_fraction * its full scale cannot come from the sensor (a
  // saturated axis reads its full scale, not more): rejected like a non-finite one (counted as
  // beyond_limit_imu), never integrated.
  double reject_fraction{2.0};
  /// An axis at its full scale: it reads the limit whatever the motion was (clipped).
  bool gyro_clipped(double rad_s) const { return std::abs(rad_s) >= limit_fraction * gyro_limit_rad_s; }
  bool acc_clipped(double m_s2) const { return std::abs(m_s2) >= limit_fraction * acc_limit_m_s2; }
};

/// What predict_guarded saw (each IMU sample counted once, however many predictions hold it).
struct ImuGuardCounters {
  std::uint64_t gyro_clipped{0};
  std::uint64_t acc_clipped{0};
  std::uint64_t gaps{0};
  double max_gap_s{0.0};
  std::uint64_t nonfinite_imu{0};
  std::uint64_t beyond_limit_imu{0};  // beyond reject_fraction * full scale: rejected
};

/// Which engine runs the full filter: the EKF of chapter 6 (default, the thesis reproduction) or
/// the unscented filter its section 6-6 recommends (docs/estimation.md, "Sigma-point engine"), in
/// either formulation.
enum class FilterEngine { kEkf, kUkf };

/// The attitude's parametrisation. kEuler: the thesis's state (6-29), Euler angles, singular at
/// theta = +-90 deg. kMekf: the error-state (multiplicative) filter of nav_mekf_model.hpp, the
/// nominal position, NED velocity, biases and a unit quaternion outside the filter and their
/// 15-state error inside it (exact IR rays; on the EKF, or with kUkf the sigma points of the error
/// around the nominal, docs/estimation.md "Unscented error-state full filter"). Both take the same
/// Q, R and initial sigmas and show the same state() (the Euler state of (6-29)).
enum class FullFormulation { kEuler, kMekf };

/// Q as printed in App. H-1 (the variances of the thesis's noise samples at dt = 0.01 s, A-1;
/// Qc = Q * q_sample_period_s), R as printed in H-1.
struct FullTuning {
  Eigen::Vector3d gyro_noise_var{0.005, 0.002, 0.003};   // H-1 Q(1:3) [(rad/s)^2]
  Eigen::Vector3d gyro_bias_walk_var{0.08, 0.08, 0.03};  // H-1 Q(4:6) [(rad/s^2)^2]
  Eigen::Vector3d acc_noise_var{2.0, 2.0, 1.0};          // H-1 Q(7:9) [(m/s^2)^2]
  Eigen::Vector3d acc_bias_walk_var{1.0, 1.0, 1.0};      // H-1 Q(10:12) [(m/s^3)^2]
  double q_sample_period_s{0.01};                        // A-1 dt
  Eigen::Vector3d mag_var{3e-5, 5e-5, 6e-6};             // H-1 R(1:3) [-]
  std::array<double, math::kIrSensorCount> ir_var_m2{0.01, 0.01, 0.01, 0.01, 0.01, 0.01};  // H-1 R(4:9) [m^2]
  IrModelForm ir_form{IrModelForm::kExact};
  // Initial uncertainty (initialise_from_samples).
  double initial_sigma_velocity_m_s{0.1};     // starts at rest
  double initial_sigma_acc_bias_m_s2{0.2};    // ~2x the A-2 initial bias (9.81/100)
  double initial_sigma_gyro_bias_rad_s{0.05}; // ~2x the A-2 initial bias (1 bit)
  double initial_sigma_min_yaw_rad{0.02};
  double initial_sigma_min_position_m{0.02};
  EkfOptions ekf{};                           // integrator and discretisation of either engine
  FilterEngine engine{FilterEngine::kEkf};
  FullFormulation formulation{FullFormulation::kEuler};  // kMekf: ir_form kExact, either engine
  /// kMekf only: the magnetometer as the heading of the field in the nominal earth frame
  /// (ErrorStateHeadingMeasurement, R = mag_heading_var_rad2) with the tilt rows of the gain held
  /// at zero (constrained_update.hpp), instead of the 3-D field (6-27d..f): on real data the
  /// field's direction varies by degrees across a room, and its dip would tilt the estimate in the
  /// direction the accelerometer bias hides (docs/estimation.md).
  bool mag_heading_only{false};
  double mag_heading_var_rad2{1e-2};  // [rad^2]
  /// kMekf only: the IMU's scale-factor and misalignment errors as noise that grows with the signal:
  /// (gyro_scale_sigma |omega|)^2 is added to every gyro noise variance of the step and
  /// (acc_scale_sigma |f|)^2 to every accelerometer one (as AhrsTuning::gyro_scale_sigma). A MEMS
  /// IMU's ~1-2 % of a hand-held log's 600 deg/s and 9 g are rate and force errors the white noise
  /// of a still window does not hold (docs/estimation.md, "Error-state full filter"). 0: off.
  double gyro_scale_sigma{0.0};  // [-]
  double acc_scale_sigma{0.0};   // [-]
  UkfOptions ukf{};                           // engine == kUkf only
  GateConfig mag_gate{};                      // off by default (thesis reproduction)
  std::array<GateConfig, math::kIrSensorCount> ir_gates{};
  ImuGuardConfig imu_guard{};                 // predict_guarded only

  NavModel::NoiseVector noise_psd() const;
};

/// The full filter's measurement models, as FullFilter builds them.
using FullMagMeasurement = MagMeasurement<15, kNavPhi>;
using FullIrMeasurement = IrRangeMeasurement<15, kNavX, kNavPhi>;
using FullErrorStateMagMeasurement = ErrorStateMagMeasurement<15, kNavPhi>;
using FullErrorStateIrMeasurement = ErrorStateIrRangeMeasurement<15, kNavX, kNavPhi>;

// The four engines of the full filter are instantiated once, each in its own source file
// (full_filter_ekf.cpp, full_filter_ukf.cpp, full_filter_mekf.cpp, full_filter_mekf_ukf.cpp), not in every translation unit that uses them:
// their predict and update are most of the build's compile time (docs/architecture.md, "Build").
extern template class Ekf<NavModel, kFullKinds>;
extern template UpdateResult Ekf<NavModel, kFullKinds>::update(const FullMagMeasurement&, const Eigen::Vector3d&);
extern template UpdateResult Ekf<NavModel, kFullKinds>::update(const FullIrMeasurement&, const Eigen::Matrix<double, 1, 1>&);
extern template class Ukf<NavModel, kFullKinds>;
extern template UpdateResult Ukf<NavModel, kFullKinds>::update(const FullMagMeasurement&, const Eigen::Vector3d&);
extern template UpdateResult Ukf<NavModel, kFullKinds>::update(const FullIrMeasurement&, const Eigen::Matrix<double, 1, 1>&);
extern template class Ekf<NavMekfModel, kFullKinds>;
extern template UpdateResult Ekf<NavMekfModel, kFullKinds>::update(const FullErrorStateMagMeasurement&, const Eigen::Vector3d&);
extern template UpdateResult Ekf<NavMekfModel, kFullKinds>::update(const FullErrorStateIrMeasurement&,
                                                                    const Eigen::Matrix<double, 1, 1>&);
extern template class Ukf<NavMekfModel, kFullKinds>;
extern template UpdateResult Ukf<NavMekfModel, kFullKinds>::update(const FullErrorStateMagMeasurement&, const Eigen::Vector3d&);
extern template UpdateResult Ukf<NavMekfModel, kFullKinds>::update(const FullErrorStateIrMeasurement&,
                                                                    const Eigen::Matrix<double, 1, 1>&);

/// The Euler view of (6-29) of an error-state estimate (nav_mekf_model.hpp): the nominal position,
/// the body velocity R^T v, the biases and the Euler angles of q, and the error covariance
/// P_error (dp, dv NED, dlambda_A, dtheta earth frame, dlambda_g) mapped to it to first order:
/// du = R^T dv + R^T [v x] dtheta, d eta = E(phi, theta) R^T dtheta (so3.hpp). The one mapping for
/// FullFilter's kMekf view and for any other error-state estimate (the onboard filter's logs).
void euler_view_of_error_state(const Eigen::Vector3d& p_ned, const Eigen::Vector3d& v_ned, const Eigen::Vector3d& acc_bias,
                               const Eigen::Quaterniond& q_ned_body, const Eigen::Vector3d& gyro_bias,
                               const NavModel::StateMatrix& P_error, NavModel::StateVector& x, NavModel::StateMatrix& P);

class FullFilter {
 public:
  using Engine = Ekf<NavModel, kFullKinds>;
  using UnscentedEngine = Ukf<NavModel, kFullKinds>;
  using ErrorStateEngine = Ekf<NavMekfModel, kFullKinds>;
  using ErrorStateUnscentedEngine = Ukf<NavMekfModel, kFullKinds>;
  using ErrorStateCore = EngineCore<NavMekfModel, kFullKinds>;
  using State = NavModel::StateVector;
  using Covariance = NavModel::StateMatrix;
  using Ranges = std::array<std::optional<double>, math::kIrSensorCount>;

  explicit FullFilter(const FullSetup& setup = {}, const FullTuning& tuning = {});

  void initialise(std::uint64_t time_us, const State& x, const Covariance& P);
  /// From (averaged) samples at rest: attitude from acc and mag, position from the ranges
  /// present, velocity and biases zero; n_samples: how many samples were averaged.
  void initialise_from_samples(std::uint64_t time_us, const Eigen::Vector3d& acc_m_s2,
                               const Eigen::Vector3d& mag_body, const Ranges& ranges_m,
                               int n_samples = 1);
  bool initialised() const { return last_time_us_.has_value(); }
  /// How many times the filter has been (re-)initialised: a reset is visible to its observers.
  std::uint64_t initialisations() const { return initialisations_; }
  /// Per axis (x, y, z) the number of ranges the last initialise_from_samples placed it with (0:
  /// the room's centre, sigma size/sqrt(12)); {0, 0, 0} after initialise().
  const std::array<int, 3>& initial_position_counts() const { return initial_position_counts_; }
  /// Sets position axis k (0..2, NED) to value_m with standard deviation sigma_m, uncorrelated
  /// with the other states: the fusion-timeout reset of a source the gates kept rejecting
  /// (docs/reliability.md, "Fusion timeout").
  void reset_position_axis(int axis, double value_m, double sigma_m);
  /// Sets the yaw to psi_rad with standard deviation sigma_rad, uncorrelated with the other
  /// states: the magnetometer's fusion-timeout reset (docs/reliability.md, "Faults").
  void reset_yaw(double psi_rad, double sigma_rad);
  /// reset_yaw to this reading's heading at the current roll and pitch (heading_from_mag, the
  /// sigma of one reading at the current tilt's sigma); returns what it set.
  HeadingReset reset_yaw_to_mag(const Eigen::Vector3d& mag_body);

  /// Integrates from the last time to time_us with this IMU sample held (6-10).
  void predict(std::uint64_t time_us, const Eigen::Vector3d& gyro_rad_s,
               const Eigen::Vector3d& acc_m_s2);
  /// predict() with the IMU checks of tuning().imu_guard: imu_time_us is the time of the sample
  /// held (for the gap and to count each sample once). Never throws for a non-finite sample.
  void predict_guarded(std::uint64_t time_us, std::uint64_t imu_time_us, const Eigen::Vector3d& gyro_rad_s,
                       const Eigen::Vector3d& acc_m_s2);
  const ImuGuardCounters& imu_counters() const { return imu_counters_; }
  /// Any unit: normalised first (5-3-3).
  UpdateResult update_mag(const Eigen::Vector3d& mag_body);
  /// sensor_index 0..5 = X1, X2, Y1, Y2, Z1, Z2.
  UpdateResult update_ir(int sensor_index, double range_m);

  /// The measurement model of one IR sensor with this filter's setup and tuning.
  FullIrMeasurement ir_measurement(int sensor_index) const;

  /// The state of (6-29) in either formulation; kMekf: the nominal position, the body velocity
  /// R^T v, the nominal biases and the Euler angles of the nominal quaternion.
  const State& state() const;
  /// The covariance of state(); kMekf: the error state's mapped to first order (du = R^T dv +
  /// R^T [v x] dtheta, d eta = E(phi, theta) R^T dtheta; docs/estimation.md), which grows without
  /// bound near theta = +-90 deg where the Euler angles are singular.
  const Covariance& covariance() const;
  /// Per-kind counters; kFullMag counts the heading updates when mag_heading_only.
  const MeasurementStats& stats(FullMeasurementKind kind) const {
    if (kind == kFullMag && tuning_.mag_heading_only) return heading_stats_;
    return mekf_ ? error_state_core().stats(kind) : core().stats(kind);
  }
  FullFormulation formulation() const { return tuning_.formulation; }
  /// The attitude q_ned_body: the nominal quaternion (kMekf) or that of the Euler angles.
  Eigen::Quaterniond attitude() const;
  /// The velocity in NED: the nominal (kMekf) or R v_body.
  Eigen::Vector3d velocity_ned() const;
  /// The covariance of the error [dp, dv (NED), dlambda_A, dtheta (earth frame), dlambda_g]
  /// (nav_mekf_model.hpp): the error state's (kMekf) or the Euler covariance mapped to it (kEuler).
  /// Defined at every attitude (the consistency tests' NEES).
  Covariance error_covariance() const;
  std::optional<std::uint64_t> time_us() const { return last_time_us_; }
  const FullSetup& setup() const { return setup_; }
  const FullTuning& tuning() const { return tuning_; }
  /// The EKF engine (tuning().engine == kEkf; throws std::logic_error otherwise and with kMekf).
  const Engine& engine() const;
  /// The unscented engine (tuning().engine == kUkf with kEuler; throws std::logic_error otherwise).
  const UnscentedEngine& unscented_engine() const;
  /// The error-state EKF engine (kMekf with kEkf; throws std::logic_error otherwise).
  const ErrorStateEngine& error_state_engine() const;
  /// The error-state unscented engine (kMekf with kUkf; throws std::logic_error otherwise).
  const ErrorStateUnscentedEngine& error_state_unscented_engine() const;
  /// What both error-state engines share (the error x, its P, the model, gates and counters);
  /// throws std::logic_error with kEuler.
  const ErrorStateCore& error_state_core() const;
  /// What both Euler engines share (x, P, the model, gates and counters); throws
  /// std::logic_error with kMekf.
  const EngineCore<NavModel, kFullKinds>& core() const;
  const Eigen::Vector3d& mag_reference_ned() const { return m_ned_; }

 private:
  FullSetup setup_;
  FullTuning tuning_;
  Eigen::Vector3d m_ned_;
  std::variant<Engine, UnscentedEngine> engine_;  // the one tuning.engine names (unused with kMekf)
  EngineCore<NavModel, kFullKinds>& mutable_core();
  // kMekf: the error-state engine tuning.engine names, the nominal and the Euler view of it.
  std::optional<std::variant<ErrorStateEngine, ErrorStateUnscentedEngine>> mekf_;
  ErrorStateCore& mutable_error_state_core();
  MeasurementStats heading_stats_{};  // mag_heading_only
  Eigen::Vector3d p_nominal_{0.0, 0.0, 0.0};
  Eigen::Vector3d v_nominal_{0.0, 0.0, 0.0};  // NED
  Eigen::Vector3d acc_bias_nominal_{0.0, 0.0, 0.0};
  Eigen::Quaterniond q_nominal_{1.0, 0.0, 0.0, 0.0};
  Eigen::Vector3d gyro_bias_nominal_{0.0, 0.0, 0.0};
  // The Euler view, computed when asked for (a 15 x 15 congruence: not after every step).
  mutable State euler_state_{State::Zero()};
  mutable Covariance euler_covariance_{Covariance::Identity()};
  mutable bool view_stale_{true};
  // kMekf: moves the error state into the nominal and zeroes it; the Euler view of the nominal.
  void inject_error();
  void refresh_euler_view() const;
  NavModel::NoiseVector noise_psd() const;
  void set_noise_psd(const NavModel::NoiseVector& psd);
  std::optional<std::uint64_t> last_time_us_;
  std::uint64_t initialisations_{0};
  std::array<int, 3> initial_position_counts_{};
  // predict_guarded's state.
  ImuGuardCounters imu_counters_{};
  std::optional<std::uint64_t> guard_sample_us_;  // the held sample last checked
  std::optional<std::uint64_t> guard_gap_us_;     // the held sample last counted as a gap
  std::array<bool, 6> guard_clipped_{};           // its clipped axes: gyro xyz, acc xyz
  std::optional<Eigen::Vector3d> good_gyro_, good_acc_;
};

}  // namespace quadnav::estimation
