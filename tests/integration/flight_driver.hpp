#pragma once
// Runs the full filter over a simulated flight through replay::run_estimate (its StepObserver)
// and keeps the full covariance at the truth times, so that NEES can be averaged over runs per
// time, and the filter after every step (for a smoother's backward pass).

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <utility>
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

/// The full filter over `log` through replay::run_estimate itself (config's full_setup,
/// full_tuning, ir mask, init window; `truth` as its reference), recording errors and P at every
/// `stride`-th row of `truth` it meets, with `steps` the filter after the initialisation and after
/// every step, and with `estimate` what run_estimate returned (estimate.csv's rows, the summary).
inline FullRun run_full(const records::SensorLog& log, const replay::EstimateConfig& config,
                        const records::ReferenceLog& truth, int stride, std::vector<StepRecord>* steps = nullptr,
                        replay::EstimateRun* estimate = nullptr) {
  if (config.filter != replay::FilterKind::kFull) throw std::invalid_argument("run_full: config.filter must be the full filter");
  FullRun run;
  std::size_t next_truth = 0;
  // The IMU sample held over the prediction into the next step: the stepper's latest one, read
  // after the previous step (or the init window).
  Eigen::Matrix<double, 6, 1> held = Eigen::Matrix<double, 6, 1>::Zero();
  const auto latest_imu = [](const estimation::FullStepper& stepper) {
    Eigen::Matrix<double, 6, 1> imu = Eigen::Matrix<double, 6, 1>::Zero();
    if (stepper.last_gyro() && stepper.last_acc()) imu << *stepper.last_gyro(), *stepper.last_acc();
    return imu;
  };
  const auto observe = [&](const records::SensorSample* r, const estimation::FilterRunner& runner) {
    const auto& full = dynamic_cast<const estimation::FullRunner&>(runner);
    const FullFilter& filter = full.filter();
    if (r == nullptr) {  // initialised
      if (steps != nullptr) steps->push_back({*filter.time_us(), filter.state(), filter.covariance(), Eigen::Matrix<double, 6, 1>::Zero()});
      held = latest_imu(full.stepper());
      run.final_state = filter.state();
      return;
    }
    if (steps != nullptr && r->time_us > steps->back().time_us) {
      steps->push_back({r->time_us, filter.state(), filter.covariance(), held});
    }
    held = latest_imu(full.stepper());
    // Truth rows at or before this time that were not met exactly are skipped.
    while (next_truth < truth.rows.size() && truth.rows[next_truth].time_us < r->time_us) {
      next_truth += static_cast<std::size_t>(stride);
    }
    if (next_truth < truth.rows.size() && truth.rows[next_truth].time_us == r->time_us) {
      FullSnapshot snap;
      snap.time_us = r->time_us;
      snap.truth = truth_state(truth.rows[next_truth]);
      snap.error = wrapped_error(filter.state() - snap.truth);
      snap.imu = held;
      snap.P = filter.covariance();
      run.snapshots.push_back(snap);
      next_truth += static_cast<std::size_t>(stride);
    }
    run.final_state = filter.state();
  };
  replay::EstimateRun est = replay::run_estimate(log, config, &truth, observe);
  if (estimate != nullptr) *estimate = std::move(est);
  return run;
}

}  // namespace quadnav::integration
