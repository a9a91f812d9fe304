#pragma once
// The AHRS filter (6-3): AhrsModel in the EKF engine with the static accelerometer and the
// magnetometer as measurements. The physical setup (AhrsSetup) and the tuning (AhrsTuning) are
// const inputs; the estimate is the mutable state (Crazyflie's kalmanCoreParams_t vs
// kalmanCoreData_t).

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "quadnav/estimation/ahrs_model.hpp"
#include "quadnav/estimation/ekf.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

enum AhrsMeasurementKind : int { kAhrsAccel = 0, kAhrsMag, kAhrsKinds };

/// What the filter knows about the world.
struct AhrsSetup {
  double gravity_m_s2{9.806};                              // App. A-1
  math::Room room{};                                       // App. A-2 (psi_room for the field)
  double mag_inclination_rad{math::deg_to_rad(0.0)};       // App. A-2 as printed (see docs)
  double mag_declination_rad{math::deg_to_rad(60.0)};      // App. A-2 as printed
  /// Unit reference field in the room frame; overrides inclination/declination when set (e.g.
  /// estimated from a real log's first still second).
  std::optional<Eigen::Vector3d> mag_reference_ned{};
  Eigen::Vector3d reference_ned() const;
};

/// Noise and initial uncertainty. Q as printed in App. F-1: variances of the noise samples of
/// the thesis's filter at its period dt = 0.01 s; the continuous spectral density used by
/// the engine is Qc = Q * q_sample_period_s (so (6-13) with Q = Qc / dt reproduces the thesis).
struct AhrsTuning {
  Eigen::Vector3d gyro_noise_var{0.005, 0.002, 0.003};   // F-1 Q(1:3) [(rad/s)^2]
  Eigen::Vector3d gyro_bias_walk_var{0.08, 0.08, 0.03};  // F-1 Q(4:6) [(rad/s^2)^2]
  double q_sample_period_s{0.01};                        // A-1 dt
  Eigen::Vector3d acc_var{2.0, 2.0, 1.0};                // F-1 R(1:3) [(m/s^2)^2]
  Eigen::Vector3d mag_var{3e-5, 5e-5, 6e-6};             // F-1 R(4:6) [-] (normalised field)
  double initial_sigma_gyro_bias_rad_s{0.05};            // ~2x the A-2 initial bias (1 bit)
  double initial_sigma_acc_bias_m_s2{0.2};               // for the roll/pitch sigma at init
  double initial_sigma_min_yaw_rad{0.02};
  EkfOptions ekf{};
  GateConfig accel_gate{};  // off by default (thesis reproduction)
  GateConfig mag_gate{};

  AhrsModel::NoiseVector noise_psd() const;
};

class AhrsFilter {
 public:
  using Engine = Ekf<AhrsModel, kAhrsKinds>;
  using State = AhrsModel::StateVector;
  using Covariance = AhrsModel::StateMatrix;

  explicit AhrsFilter(const AhrsSetup& setup = {}, const AhrsTuning& tuning = {});

  /// Starts the filter at time_us with the given estimate.
  void initialise(std::uint64_t time_us, const State& x, const Covariance& P);
  /// Starts from (averaged) samples taken at rest: roll/pitch from acc, yaw from mag, zero gyro
  /// bias. n_samples: how many samples were averaged (sets the initial sigmas).
  void initialise_from_samples(std::uint64_t time_us, const Eigen::Vector3d& acc_m_s2,
                               const Eigen::Vector3d& mag_body, int n_samples = 1);
  bool initialised() const { return last_time_us_.has_value(); }

  /// Integrates from the last time to time_us with this gyro sample held (6-10).
  void predict(std::uint64_t time_us, const Eigen::Vector3d& gyro_rad_s);
  UpdateResult update_accel(const Eigen::Vector3d& acc_m_s2);
  /// Any unit: the sample is normalised first (5-3-3).
  UpdateResult update_mag(const Eigen::Vector3d& mag_body);

  const State& state() const { return ekf_.state(); }
  const Covariance& covariance() const { return ekf_.covariance(); }
  const MeasurementStats& stats(AhrsMeasurementKind kind) const { return ekf_.stats(kind); }
  std::optional<std::uint64_t> time_us() const { return last_time_us_; }
  const AhrsSetup& setup() const { return setup_; }
  const AhrsTuning& tuning() const { return tuning_; }
  const Engine& engine() const { return ekf_; }

 private:
  AhrsSetup setup_;
  AhrsTuning tuning_;
  Eigen::Vector3d m_ned_;
  Engine ekf_;
  std::optional<std::uint64_t> last_time_us_;
};

}  // namespace quadnav::estimation
