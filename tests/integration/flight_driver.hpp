#pragma once
// Runs the full filter over a simulated flight exactly as replay::run_estimate does (same
// initialisation window, the same step: estimation::FullStepper), but keeps the full
// covariance at the truth times so that NEES can be averaged over runs per time. The tests check
// that the final state equals run_estimate's last row bit for bit, so this is the same pipeline.

#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/estimation/full_step.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

namespace quadnav::integration {

using estimation::FullFilter;

/// Error and covariance of the full filter at one truth time.
struct FullSnapshot {
  std::uint64_t time_us{0};
  FullFilter::State truth;
  FullFilter::State error;       // estimate - truth (angles wrapped)
  FullFilter::Covariance P;
  Eigen::Matrix<double, 6, 1> imu;  // the IMU sample held over the last step [gyro, acc]
};

struct FullRun {
  std::vector<FullSnapshot> snapshots;  // every `stride`-th truth time that has a sensor row
  FullFilter::State final_state;
};

/// An estimate - truth difference with phi and psi wrapped to [-pi, pi).
inline FullFilter::State wrapped_error(FullFilter::State d) {
  d(estimation::kNavPhi) = math::wrap_pi(d(estimation::kNavPhi));
  d(estimation::kNavPsi) = math::wrap_pi(d(estimation::kNavPsi));
  return d;
}

inline FullFilter::State truth_state(const records::ReferenceRow& ref) {
  FullFilter::State t = FullFilter::State::Zero();
  t.segment<3>(estimation::kNavX) = *ref.position_ned_m;
  t.segment<3>(estimation::kNavU) = *ref.velocity_body_m_s;
  t.segment<3>(estimation::kNavBiasAx) = *ref.acc_bias_m_s2;
  t.segment<3>(estimation::kNavPhi) = *ref.euler_rad;
  t.segment<3>(estimation::kNavBiasP) = *ref.gyro_bias_rad_s;
  return t;
}

/// The filter after one step (all of a sample's updates), and the IMU sample held over the
/// prediction into it (for a smoother's backward pass).
struct StepRecord {
  std::uint64_t time_us{0};
  FullFilter::State x;
  FullFilter::Covariance P;
  Eigen::Matrix<double, 6, 1> imu_held;  // gyro, acc
};

/// The full filter over `log` with `config` (its full_setup, full_tuning, ir mask and
/// init_window_s), recording errors and P at every `stride`-th row of `truth` it meets, and, with
/// `steps`, the filter after the initialisation and after every step.
inline FullRun run_full(const records::SensorLog& log, const replay::EstimateConfig& config,
                        const records::ReferenceLog& truth, int stride, std::vector<StepRecord>* steps = nullptr) {
  // Started as run_estimate starts it (init window, reference field, IMU period).
  replay::StartedFullFilter started = replay::start_full_filter(log, config);
  FullFilter& filter = started.filter;
  const std::size_t k0 = started.next_row;
  const std::uint64_t init_us = *filter.time_us();
  // The step of run_estimate itself (estimation::FullStepper).
  estimation::FullStepper stepper(filter, config.faults, config.ir);
  for (std::size_t j = 0; j < k0; ++j) stepper.hold(log.rows[j]);

  FullRun run;
  std::size_t next_truth = 0;
  if (steps != nullptr) {
    steps->push_back({init_us, filter.state(), filter.covariance(), Eigen::Matrix<double, 6, 1>::Zero()});
  }
  for (std::size_t k = k0; k < log.rows.size(); ++k) {
    const records::SensorSample& r = log.rows[k];
    Eigen::Matrix<double, 6, 1> held = Eigen::Matrix<double, 6, 1>::Zero();
    if (stepper.last_gyro() && stepper.last_acc()) held << *stepper.last_gyro(), *stepper.last_acc();
    const bool used = stepper.step(r).used;
    if (steps != nullptr && used && r.time_us > steps->back().time_us) {
      steps->push_back({r.time_us, filter.state(), filter.covariance(), held});
    }
    // Truth rows at or before this time that were not met exactly are skipped.
    while (next_truth < truth.rows.size() && truth.rows[next_truth].time_us < r.time_us) {
      next_truth += static_cast<std::size_t>(stride);
    }
    if (next_truth < truth.rows.size() && truth.rows[next_truth].time_us == r.time_us) {
      FullSnapshot snap;
      snap.time_us = r.time_us;
      snap.truth = truth_state(truth.rows[next_truth]);
      snap.error = wrapped_error(filter.state() - snap.truth);
      if (stepper.last_gyro() && stepper.last_acc()) snap.imu << *stepper.last_gyro(), *stepper.last_acc();
      snap.P = filter.covariance();
      run.snapshots.push_back(snap);
      next_truth += static_cast<std::size_t>(stride);
    }
  }
  run.final_state = filter.state();
  return run;
}

}  // namespace quadnav::integration
