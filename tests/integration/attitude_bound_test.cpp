// The posterior Cramer-Rao bound of the full filter's 15 states on the default flight (issue 3
// item 7): can any estimator reach roll/pitch RMSE < 1 deg there with the App. A-2 bias walks?
//
// For x_{k+1} = A_k x_k + w_k, z_k = H_k x_k + v_k with Gaussian w, v and a Gaussian prior, the
// PCRLB information recursion J+ = D22 - D21 (J + D11)^-1 D12 (Tichavsky, Muravchik, Nehorai
// 1998) with D11 = A^T Qd^-1 A, D12 = -A^T Qd^-1, D22 = Qd^-1 + H^T R^-1 H is, by the matrix
// inversion lemma, the Kalman filter's covariance recursion (no Qd^-1 needed in that form), so the
// bound is computed by the filter's own engine (estimation::Ekf: Van Loan A and Qd of (6-11),
// Joseph updates) with every Jacobian taken at the TRUE state: before each prediction and each
// update the engine is reset to the truth with the bound's P kept, and each measurement is
// applied with z = h(truth) (zero innovation, the state stays at the truth). F and G come from
// estimation::NavModel with the true rate and specific force as the IMU input, H from
// MagMeasurement and the six exact IrRangeMeasurement models, Q and R from FullTuning, P0 from
// FullFilter::initialise_from_samples at the noise-free window means, and the sample times, the
// held IMU sample and the update order are those of replay::run_estimate (flight_driver.hpp).
//
// The truth at every sensor time comes from the simulator flown with noise-free, bias-free
// sensors: the flight flies on the truth, so its trajectory does not depend on the sensors (checked
// against sim::fly_in_memory(default_scenario()), bit for bit), and the samples ARE the true body
// rate and specific force. The bias states of the truth are then zero; F and H depend on the
// biases only through u - lambda (the true rate and specific force), so this is the bound at the
// true biases too. Approximations of the linearised bound: the noise enters f nonlinearly
// (-(omega x V), E(eta) omega) and is linearised at w = 0; the Jacobians are at the one true
// trajectory, not averaged over the error distribution (the vehicle states are deterministic and
// the models are linear in the biases, so only this linearisation is left).
//
// What it shows: with the A-2 walks the linearised bound is 2.1 / 2.8 deg (roll / pitch), and a
// linearised KF with the bound's gains reaches it on the simulator (so Q, R, P0 are the
// simulator's), but the EKF does better (1.5 / 2.0 deg on the same runs): the linearised bound is
// no bound here, and it cannot decide whether < 1 deg is achievable. With the H-7 walks and the
// P0 matched to the simulated initial biases it is 0.61 / 0.79 deg, below the EKF (0.67 / 0.86).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "flight_driver.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"
#include "quadnav/vehicle/dynamics.hpp"

namespace quadnav::integration {
namespace {

using estimation::FullFilter;
using estimation::kNavPhi;
using estimation::kNavPsi;
using estimation::kNavTheta;
using estimation::kNavX;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// One sensor row of the flight: its time, which sensors sampled, the exact IMU and the truth.
struct Epoch {
  std::uint64_t time_us{0};
  FullFilter::State truth{FullFilter::State::Zero()};  // biases zero (see the header)
  std::optional<Eigen::Vector3d> gyro_rad_s;           // the true body rate
  std::optional<Eigen::Vector3d> acc_m_s2;             // the true specific force (5-4)
  std::optional<Eigen::Vector3d> mag;                  // the true unit field in body axes
  std::array<std::optional<double>, 6> ir_m{};         // the true ranges
};

struct ExactFlight {
  std::vector<Epoch> epochs;
  records::SensorLog log;        // the same rows as a sensor log (for the filter cross-check)
  records::ReferenceLog truth;   // the truth at the IMU rows
};

sim::Scenario noise_free(sim::Scenario sc) {
  sensors::SensorConfig& s = sc.sensors;
  s.gyro.initial_bias_rad_s.setZero();
  s.gyro.noise_sigma_rad_s.setZero();
  s.gyro.bias_walk_sigma.setZero();
  s.accel.initial_bias_m_s2.setZero();
  s.accel.noise_sigma_m_s2.setZero();
  s.accel.bias_walk_sigma.setZero();
  s.mag.noise_sigma.setZero();
  for (sensors::IrConfig& ir : s.ir) {
    ir.channel.noise_sigma_m = 0.0;
    ir.near_channel.noise_sigma_m = 0.0;
  }
  return sc;
}

/// The default flight with noise-free sensors, the truth recorded at every sensor time.
ExactFlight fly_exact() {
  const sim::Scenario sc = noise_free(sim::default_scenario());
  sim::Simulator sim(sc);
  ExactFlight out;
  sim::SimObservers obs;
  obs.sensors = [&](const sensors::SimulatedSample& simulated) {
    const records::SensorSample& s = simulated.measured;
    // Called before the physics step: sim.truth() is the state at s.time_us.
    const vehicle::VehicleState& x = sim.truth();
    EXPECT_EQ(s.time_us, sim.time_us());
    Epoch e;
    e.time_us = s.time_us;
    e.truth.segment<3>(kNavX) = x.position_ned_m;
    e.truth.segment<3>(estimation::kNavU) = x.velocity_body_m_s;
    e.truth.segment<3>(kNavPhi) = vehicle::euler_rad(x);
    e.gyro_rad_s = s.gyro_rad_s;
    e.acc_m_s2 = s.acc_m_s2;
    e.mag = s.mag;
    e.ir_m = s.ir_m;
    if (s.gyro_rad_s) {
      EXPECT_EQ(*s.gyro_rad_s, x.rate_body_rad_s);  // noise-free: exact
    }
    out.epochs.push_back(e);
    out.log.rows.push_back(s);
    if (s.gyro_rad_s) {
      records::ReferenceRow ref;
      ref.time_us = s.time_us;
      ref.position_ned_m = x.position_ned_m;
      ref.velocity_body_m_s = x.velocity_body_m_s;
      ref.euler_rad = vehicle::euler_rad(x);
      ref.q_ned_body = x.q_ned_body;
      ref.gyro_bias_rad_s = Eigen::Vector3d::Zero();
      ref.acc_bias_m_s2 = Eigen::Vector3d::Zero();
      out.truth.rows.push_back(ref);
    }
  };
  sim.run(obs);
  out.log.columns.ir.fill(true);
  return out;
}

/// P of the bound at the 100 Hz IMU times; with a noisy log, also the errors of the linearised
/// Kalman filter that uses the bound's gains on it.
struct SigmaSeries {
  std::vector<double> t_s;
  std::vector<FullFilter::Covariance> P;
  std::vector<FullFilter::State> lkf_error;  // estimate - truth (angles wrapped), with a noisy log
  int invalid_updates{0};
};

/// The linearised PCRLB of the full filter with `cfg` (tuning, setup, IR mask, init window).
/// With `noisy` (a log of the same flight: the same rows, checked): also the linearised KF (LKF)
/// on it, x_hat propagated by NavModel with the measured IMU, corrected with the gain of the
/// bound's recursion, K (z - h(x_hat)); its error covariance is the bound's P when the model
/// (Q, R, P0) is the simulator's. With `noisy_truth` too (the noisy log's truth): F and G take
/// the MEASURED rate and specific force minus the true biases instead of the noise-free ones
/// (what the approximation "noise-free rates in F" is worth).
SigmaSeries pcrlb(const std::vector<Epoch>& ep, const replay::EstimateConfig& cfg,
                  const records::SensorLog* noisy = nullptr, const records::ReferenceLog* noisy_truth = nullptr) {
  using Cov = FullFilter::Covariance;
  using State = FullFilter::State;
  if (noisy != nullptr && noisy->rows.size() != ep.size()) throw std::invalid_argument("noisy log: other rows");
  // The initialisation window of run_estimate (flight_driver.hpp run_full), at the true samples
  // (and, for the LKF's start, at the noisy ones).
  const std::uint64_t end =
      ep.front().time_us + static_cast<std::uint64_t>(std::llround(cfg.init_window_s * 1e6));
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), mag = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_n = Eigen::Vector3d::Zero(), mag_n = Eigen::Vector3d::Zero();
  int n_acc = 0, n_mag = 0;
  std::array<double, 6> ir_sum{}, ir_sum_n{};
  std::array<int, 6> ir_n{};
  std::size_t k = 0;
  for (; k < ep.size() && (ep[k].time_us <= end || n_acc == 0 || n_mag == 0); ++k) {
    if (ep[k].acc_m_s2) {
      acc += *ep[k].acc_m_s2;
      if (noisy) acc_n += noisy->rows[k].acc_m_s2.value();
      ++n_acc;
    }
    if (ep[k].mag) {
      mag += ep[k].mag->normalized();
      if (noisy) mag_n += noisy->rows[k].mag.value().normalized();
      ++n_mag;
    }
    for (std::size_t i = 0; i < 6; ++i) {
      if (ep[k].ir_m[i]) {
        ir_sum[i] += *ep[k].ir_m[i];
        if (noisy) ir_sum_n[i] += noisy->rows[k].ir_m[i].value();
        ++ir_n[i];
      }
    }
  }
  FullFilter init(cfg.full_setup, cfg.full_tuning);
  FullFilter::Ranges ranges{}, ranges_n{};
  for (std::size_t i = 0; i < 6; ++i) {
    if (ir_n[i] > 0 && ((cfg.ir >> i) & 1u)) {
      ranges[i] = ir_sum[i] / ir_n[i];
      ranges_n[i] = ir_sum_n[i] / ir_n[i];
    }
  }
  State x_hat = State::Zero();
  if (noisy) {
    init.initialise_from_samples(ep[k - 1].time_us, acc_n / n_acc, mag_n / n_mag, ranges_n, n_acc);
    x_hat = init.state();
  }
  init.initialise_from_samples(ep[k - 1].time_us, acc / n_acc, mag / n_mag, ranges, n_acc);
  Cov P = init.covariance();

  // The filter's engine, process model and measurement models; only the linearisation point moves.
  const estimation::NavModel nav(cfg.full_tuning.noise_psd(), cfg.full_setup.gravity_m_s2);
  FullFilter::Engine engine(nav, cfg.full_tuning.ekf);
  const estimation::MagMeasurement<15, kNavPhi> mag_model(init.mag_reference_ned(), cfg.full_tuning.mag_var,
                                                          estimation::kFullMag);
  std::optional<Eigen::Vector3d> gyro, force, gyro_n, force_n;
  for (std::size_t j = 0; j < k; ++j) {
    if (ep[j].gyro_rad_s) gyro = ep[j].gyro_rad_s;
    if (ep[j].acc_m_s2) force = ep[j].acc_m_s2;
    if (noisy && noisy->rows[j].gyro_rad_s) gyro_n = noisy->rows[j].gyro_rad_s;
    if (noisy && noisy->rows[j].acc_m_s2) force_n = noisy->rows[j].acc_m_s2;
  }
  SigmaSeries out;
  // Update at the truth x with z = h(x) + (z_noisy - h(x_hat)): P as the bound's, and the state
  // correction the engine makes is the LKF's K (z_noisy - h(x_hat)).
  const auto apply = [&](const auto& model, const State& x, const auto* z_noisy) {
    constexpr int M = std::remove_cvref_t<decltype(model)>::kDim;
    Eigen::Matrix<double, M, 1> h, h_hat;
    Eigen::Matrix<double, M, 15> H, H_hat;
    if (!model.evaluate(x, h, H)) {
      ++out.invalid_updates;
      return;
    }
    Eigen::Matrix<double, M, 1> z = h;
    if (z_noisy != nullptr && model.evaluate(x_hat, h_hat, H_hat)) z += *z_noisy - h_hat;
    engine.reset(x, P);
    if (engine.update(model, z).status != estimation::UpdateStatus::kAccepted) ++out.invalid_updates;
    State dx = engine.state() - x;
    dx(kNavPhi) = math::wrap_pi(dx(kNavPhi));
    dx(kNavPsi) = math::wrap_pi(dx(kNavPsi));
    x_hat += dx;
    nav.normalise(x_hat);
    P = engine.covariance();
  };
  for (std::size_t prev = k - 1; k < ep.size(); prev = k++) {
    const Epoch& e = ep[k];
    const double dt_s = static_cast<double>(e.time_us - ep[prev].time_us) * 1e-6;
    if (gyro && force) {  // (6-11) with F, G at the truth of the previous row and the true IMU held
      engine.reset(ep[prev].truth, P);
      estimation::NavModel::InputVector u;
      u << *gyro, *force;
      engine.predict(u, dt_s);
      P = engine.covariance();
    }
    if (noisy && gyro_n && force_n) {  // (6-10) as the filter, Euler
      estimation::NavModel::InputVector u;
      u << *gyro_n, *force_n;
      x_hat += nav.derivative(x_hat, u, estimation::NavModel::NoiseVector::Zero()) * dt_s;
      nav.normalise(x_hat);
    }
    const records::SensorSample* r = noisy ? &noisy->rows[k] : nullptr;
    if (r && r->time_us != e.time_us) throw std::invalid_argument("noisy log: other times");
    if (e.mag) {
      const Eigen::Vector3d zn = r ? Eigen::Vector3d(r->mag.value().normalized()) : Eigen::Vector3d::Zero();
      apply(mag_model, e.truth, r ? &zn : nullptr);
    }
    for (int i = 0; i < 6; ++i) {
      const auto si = static_cast<std::size_t>(i);
      if (e.ir_m[si] && ((cfg.ir >> i) & 1u)) {
        const Eigen::Matrix<double, 1, 1> zn(r ? r->ir_m[si].value() : 0.0);
        apply(init.ir_measurement(i), e.truth, r ? &zn : nullptr);
      }
    }
    if (e.gyro_rad_s) gyro = e.gyro_rad_s;
    if (e.acc_m_s2) force = e.acc_m_s2;
    if (noisy_truth != nullptr && r != nullptr && r->gyro_rad_s && r->acc_m_s2) {
      const records::ReferenceRow* ref = noisy_truth->at(e.time_us, 0);
      if (ref == nullptr) throw std::invalid_argument("noisy truth: no row at an IMU time");
      gyro = *r->gyro_rad_s - *ref->gyro_bias_rad_s;
      force = *r->acc_m_s2 - *ref->acc_bias_m_s2;
    }
    if (r && r->gyro_rad_s) gyro_n = r->gyro_rad_s;
    if (r && r->acc_m_s2) force_n = r->acc_m_s2;
    if (e.time_us % 10000 == 0) {  // the 100 Hz truth times
      out.t_s.push_back(static_cast<double>(e.time_us) * 1e-6);
      out.P.push_back(P);
      if (noisy) {
        State err = x_hat - e.truth;  // the bias errors are not used (the truth's biases are zero)
        err(kNavPhi) = math::wrap_pi(err(kNavPhi));
        err(kNavPsi) = math::wrap_pi(err(kNavPsi));
        out.lkf_error.push_back(err);
      }
    }
  }
  return out;
}

struct AngleStats {
  double rms{0.0}, end{0.0}, min{1e9}, max{0.0};  // of sqrt(variance) [deg or m]
};

/// Statistics of sqrt(sum of P(i, i) over `idx`) (one angle, the tilt, the 3-D position) from t0_s.
AngleStats stats_of(const SigmaSeries& s, std::initializer_list<int> idx, double t0_s, double scale) {
  AngleStats a;
  double sum = 0.0, n = 0.0;
  for (std::size_t k = 0; k < s.P.size(); ++k) {
    if (s.t_s[k] < t0_s) continue;
    double var = 0.0;
    for (int i : idx) var += s.P[k](i, i);
    const double sigma = scale * std::sqrt(var);
    sum += sigma * sigma;
    n += 1.0;
    a.min = std::min(a.min, sigma);
    a.max = std::max(a.max, sigma);
    a.end = sigma;
  }
  a.rms = std::sqrt(sum / n);
  return a;
}

struct BoundFigures {
  AngleStats roll, pitch, yaw, tilt, position_all, position_after5;
};

BoundFigures figures(const SigmaSeries& s, const char* name) {
  BoundFigures f;
  f.roll = stats_of(s, {kNavPhi}, 5.0, kRadToDeg);
  f.pitch = stats_of(s, {kNavTheta}, 5.0, kRadToDeg);
  f.yaw = stats_of(s, {kNavPsi}, 5.0, kRadToDeg);
  f.tilt = stats_of(s, {kNavPhi, kNavTheta}, 5.0, kRadToDeg);
  f.position_all = stats_of(s, {kNavX, kNavX + 1, kNavX + 2}, 0.0, 1.0);
  f.position_after5 = stats_of(s, {kNavX, kNavX + 1, kNavX + 2}, 5.0, 1.0);
  const auto line = [&](const char* what, const AngleStats& a, const char* unit) {
    std::printf("figure: %s bound %-5s RMS after 5 s %.3f %s, end %.3f, min %.3f, max %.3f\n", name, what,
                a.rms, unit, a.end, a.min, a.max);
  };
  line("roll", f.roll, "deg");
  line("pitch", f.pitch, "deg");
  line("yaw", f.yaw, "deg");
  line("tilt", f.tilt, "deg");
  line("pos3d", f.position_after5, "m");
  std::printf("figure: %s bound pos3d RMS over the whole flight %.4f m\n", name, f.position_all.rms);
  return f;
}

replay::EstimateConfig full_config(bool h7) {
  replay::EstimateConfig cfg;
  cfg.filter = replay::FilterKind::kFull;
  if (h7) {  // as default_flight_mc_test.cpp: App. H-7, Q walks / 100
    cfg.full_tuning.gyro_bias_walk_var /= 100.0;
    cfg.full_tuning.acc_bias_walk_var /= 100.0;
  }
  return cfg;
}

TEST(AttitudeBound, ExactFlightIsTheDefaultFlightsTruthAndSampleTimes) {
  // The noise-free flight has the default flight's sample times, sensors present and truth.
  const ExactFlight exact = fly_exact();
  const sim::FlightLog flight = sim::fly_in_memory(sim::default_scenario());
  ASSERT_EQ(exact.epochs.size(), flight.sensors.rows.size());
  int mismatched = 0;
  for (std::size_t k = 0; k < exact.epochs.size(); ++k) {
    const Epoch& e = exact.epochs[k];
    const records::SensorSample& r = flight.sensors.rows[k];
    bool same = e.time_us == r.time_us && e.gyro_rad_s.has_value() == r.gyro_rad_s.has_value() &&
                e.acc_m_s2.has_value() == r.acc_m_s2.has_value() && e.mag.has_value() == r.mag.has_value();
    for (std::size_t i = 0; i < 6; ++i) same = same && e.ir_m[i].has_value() == r.ir_m[i].has_value();
    mismatched += same ? 0 : 1;
  }
  EXPECT_EQ(mismatched, 0);
  std::size_t j = 0, compared = 0;
  for (const records::ReferenceRow& ref : flight.truth.rows) {
    while (j < exact.epochs.size() && exact.epochs[j].time_us < ref.time_us) ++j;
    if (j == exact.epochs.size() || exact.epochs[j].time_us != ref.time_us) continue;
    EXPECT_EQ(exact.epochs[j].truth.segment<3>(kNavX), *ref.position_ned_m) << ref.time_us;
    EXPECT_EQ(exact.epochs[j].truth.segment<3>(kNavPhi), *ref.euler_rad) << ref.time_us;
    ++compared;
  }
  EXPECT_GT(compared, 5900u);  // every 10 ms of the 60 s
}

TEST(AttitudeBound, RecursionIsTheFiltersCovarianceAtTheTruth) {
  // The full filter on the noise-free log stays at the truth to within its small discretisation
  // error, so its P must match the bound's P (same P0, Q, R, times, engine) closely; a bound
  // built with other times, Q, R or P0 would not. Measured: max relative difference of the
  // attitude sigmas over the flight < 1 % (printed).
  const ExactFlight exact = fly_exact();
  const replay::EstimateConfig cfg = full_config(false);
  const SigmaSeries bound = pcrlb(exact.epochs, cfg);
  EXPECT_EQ(bound.invalid_updates, 0);
  const FullRun fr = run_full(exact.log, cfg, exact.truth, 1);
  ASSERT_GT(fr.snapshots.size(), 5900u);
  std::size_t b = 0;
  double max_rel = 0.0, max_att_err_deg = 0.0;
  for (const FullSnapshot& s : fr.snapshots) {
    const double t = static_cast<double>(s.time_us) * 1e-6;
    while (b < bound.t_s.size() && bound.t_s[b] < t - 1e-9) ++b;
    ASSERT_LT(b, bound.t_s.size());
    ASSERT_NEAR(bound.t_s[b], t, 1e-9);
    for (int i = kNavPhi; i <= kNavPsi; ++i) {
      const double rel = std::sqrt(s.P(i, i) / bound.P[b](i, i)) - 1.0;
      max_rel = std::max(max_rel, std::abs(rel));
      max_att_err_deg = std::max(max_att_err_deg, kRadToDeg * std::abs(s.error(i)));
    }
  }
  std::printf("filter on noise-free data vs bound: max |sigma_filter / sigma_bound - 1| (attitude) %.4f, "
              "max attitude error %.3f deg\n", max_rel, max_att_err_deg);
  EXPECT_LT(max_rel, 0.02);
}

constexpr int kRuns = 10;  // Monte Carlo runs of the LKF and the EKF (seeds 1000.., as the MC test)

struct McFigures {
  Eigen::Vector3d lkf_rmse_deg{0, 0, 0}, ekf_rmse_deg{0, 0, 0}, ekf_sigma_deg{0, 0, 0};  // after 5 s
  double lkf_position_rmse_m{0.0}, ekf_position_rmse_m{0.0};  // 3-D, the whole flight
};

/// The LKF with the bound's gains and the full filter (run_estimate's pipeline) on kRuns noisy
/// flights with the walks of `h7`; the LKF with the P0 of `lkf_cfg`.
McFigures monte_carlo(const std::vector<Epoch>& ep, bool h7, const replay::EstimateConfig& lkf_cfg) {
  Eigen::Vector3d lkf_sq(0, 0, 0), ekf_sq(0, 0, 0), ekf_var(0, 0, 0);
  double lkf_n = 0.0, ekf_n = 0.0, lkf_pos = 0.0, lkf_pos_n = 0.0, ekf_pos = 0.0, ekf_pos_n = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    sim::Scenario sc = sim::default_scenario();
    sc.seed = 1000 + static_cast<std::uint64_t>(run);
    if (h7) {
      sc.sensors.gyro.bias_walk_sigma /= 10.0;
      sc.sensors.accel.bias_walk_sigma /= 10.0;
    }
    const sim::FlightLog fl = sim::fly_in_memory(sc);
    const SigmaSeries lkf = pcrlb(ep, lkf_cfg, &fl.sensors);
    for (std::size_t j = 0; j < lkf.t_s.size(); ++j) {
      lkf_pos += lkf.lkf_error[j].segment<3>(kNavX).squaredNorm();
      lkf_pos_n += 1.0;
      if (lkf.t_s[j] < 5.0) continue;
      lkf_sq += lkf.lkf_error[j].segment<3>(kNavPhi).cwiseAbs2();
      lkf_n += 1.0;
    }
    const FullRun fr = run_full(fl.sensors, full_config(h7), fl.truth, 10);
    for (const FullSnapshot& snap : fr.snapshots) {
      ekf_pos += snap.error.segment<3>(kNavX).squaredNorm();
      ekf_pos_n += 1.0;
      if (static_cast<double>(snap.time_us) * 1e-6 < 5.0) continue;
      ekf_sq += snap.error.segment<3>(kNavPhi).cwiseAbs2();
      ekf_var += snap.P.diagonal().segment<3>(kNavPhi);
      ekf_n += 1.0;
    }
  }
  McFigures m;
  m.lkf_rmse_deg = kRadToDeg * (lkf_sq / lkf_n).cwiseSqrt();
  m.ekf_rmse_deg = kRadToDeg * (ekf_sq / ekf_n).cwiseSqrt();
  m.ekf_sigma_deg = kRadToDeg * (ekf_var / ekf_n).cwiseSqrt();
  m.lkf_position_rmse_m = std::sqrt(lkf_pos / lkf_pos_n);
  m.ekf_position_rmse_m = std::sqrt(ekf_pos / ekf_pos_n);
  const char* name = h7 ? "H-7" : "A-2";
  std::printf("figure: %s %d runs, RMSE after 5 s roll/pitch/yaw: LKF %.3f %.3f %.3f deg, EKF %.3f %.3f %.3f "
              "deg (EKF sigma %.3f %.3f %.3f); 3-D position RMSE LKF %.4f m, EKF %.4f m\n",
              name, kRuns, m.lkf_rmse_deg(0), m.lkf_rmse_deg(1), m.lkf_rmse_deg(2), m.ekf_rmse_deg(0),
              m.ekf_rmse_deg(1), m.ekf_rmse_deg(2), m.ekf_sigma_deg(0), m.ekf_sigma_deg(1), m.ekf_sigma_deg(2),
              m.lkf_position_rmse_m, m.ekf_position_rmse_m);
  return m;
}

/// The filter's P0 built with the initial bias sigmas of the simulator's fixed initial biases
/// (1 bit each, App. A-2) instead of the filter's 2x; `known`: the initial biases known (a genie:
/// a lower bound on what knowing them less can give).
replay::EstimateConfig matched_prior(bool h7, bool known) {
  replay::EstimateConfig c = full_config(h7);
  c.full_tuning.initial_sigma_acc_bias_m_s2 = known ? 1e-6 : sensors::kAccBit_m_s2;
  c.full_tuning.initial_sigma_gyro_bias_rad_s = known ? 1e-6 : sensors::kGyroBitY_rad_s;
  return c;
}

TEST(AttitudeBound, A2WalksBoundAboveOneDegreeButTheEkfBeatsIt) {
  const ExactFlight exact = fly_exact();
  const SigmaSeries s = pcrlb(exact.epochs, full_config(false));
  EXPECT_EQ(s.invalid_updates, 0);
  const BoundFigures f = figures(s, "A-2");
  // Measured: roll 2.137, pitch 2.770, tilt 3.498 deg RMS after 5 s (end 2.12 / 3.68; min 1.22 /
  // 2.10, max 2.88 / 3.68); yaw 0.115 deg. The linearised bound is far above 1 deg.
  EXPECT_GT(f.roll.rms, 1.8);
  EXPECT_GT(f.pitch.rms, 2.3);
  EXPECT_GT(f.tilt.rms, 3.0);
  EXPECT_GT(f.roll.min, 1.0);
  EXPECT_GT(f.pitch.min, 1.0);
  EXPECT_LT(f.roll.rms, 2.5);
  EXPECT_LT(f.pitch.rms, 3.2);
  // It is the walks, not the filter's (pessimistic) prior: with the initial biases known the
  // bound is 2.066 / 2.677 deg.
  const BoundFigures known = figures(pcrlb(exact.epochs, matched_prior(false, true)), "A-2 biases-known");
  EXPECT_GT(known.roll.rms, 0.9 * f.roll.rms);
  EXPECT_GT(known.pitch.rms, 0.9 * f.pitch.rms);
  // The LKF with the bound's gains reaches it (2.195 / 2.837 deg over 10 runs: the model, Q, R
  // and P0, is the simulator's), but the EKF does better on the same runs (1.533 / 2.011 deg,
  // 0.72x): the linearised bound is NOT a lower bound for this nonlinear problem with the A-2
  // walks; the information the EKF uses in the weak direction (tilt about the horizontal field
  // vs the horizontal acc bias) depends on the linearisation point by much more than the errors'
  // size would suggest. It can neither show nor rule out < 1 deg.
  const McFigures mc = monte_carlo(exact.epochs, false, full_config(false));
  EXPECT_GT(mc.lkf_rmse_deg(0), 0.85 * f.roll.rms);
  EXPECT_LT(mc.lkf_rmse_deg(0), 1.2 * f.roll.rms);
  EXPECT_GT(mc.lkf_rmse_deg(1), 0.85 * f.pitch.rms);
  EXPECT_LT(mc.lkf_rmse_deg(1), 1.2 * f.pitch.rms);
  EXPECT_LT(mc.ekf_rmse_deg(0), 0.85 * f.roll.rms);
  EXPECT_LT(mc.ekf_rmse_deg(1), 0.85 * f.pitch.rms);
  EXPECT_GT(mc.ekf_rmse_deg(0), 1.0);  // and the EKF itself is not below 1 deg (issue 3 item 7)
  EXPECT_GT(mc.ekf_rmse_deg(1), 1.0);
  // Part of the gap is the noise-free rates in F: with the measured rate and specific force
  // (minus the true biases) in F, G the bound is 1.942 / 2.509 deg (one run, seed 1000); the EKF's
  // own sigma is 1.307 / 1.706 deg.
  {
    sim::Scenario sc = sim::default_scenario();
    sc.seed = 1000;
    const sim::FlightLog fl = sim::fly_in_memory(sc);
    const BoundFigures m = figures(pcrlb(exact.epochs, full_config(false), &fl.sensors, &fl.truth),
                                   "A-2 measured-rates-in-F");
    EXPECT_LT(m.roll.rms, f.roll.rms);
    EXPECT_LT(m.pitch.rms, f.pitch.rms);
    EXPECT_GT(m.roll.rms, mc.ekf_sigma_deg(0));
    EXPECT_GT(m.pitch.rms, mc.ekf_sigma_deg(1));
  }
  // Position: the bound 0.0379 m RMS over the flight, the EKF 0.0380 m: position is linear enough
  // that the EKF is at the bound.
  EXPECT_LT(f.position_all.rms, 1.02 * mc.ekf_position_rmse_m);
  EXPECT_GT(f.position_all.rms, 0.9 * mc.ekf_position_rmse_m);
}

TEST(AttitudeBound, H7WalksBoundBelowTheEkf) {
  const ExactFlight exact = fly_exact();
  // With the filter's own P0 (initial bias sigma 0.2 m/s^2, 2x the simulated 1-bit bias), the
  // bound is 0.760 / 0.997 deg, ABOVE the EKF's 0.71 / 0.90 deg: with the small H-7 walks the
  // pessimistic prior of the weak direction is never forgotten. With the P0 matched to the
  // simulated initial biases (1 bit) it is 0.613 / 0.794 deg (tilt 1.003), and with them known
  // 0.529 / 0.681 deg.
  const SigmaSeries own = pcrlb(exact.epochs, full_config(true));
  const SigmaSeries s = pcrlb(exact.epochs, matched_prior(true, false));
  EXPECT_EQ(own.invalid_updates, 0);
  EXPECT_EQ(s.invalid_updates, 0);
  const BoundFigures fo = figures(own, "H-7 filter-P0");
  const BoundFigures f = figures(s, "H-7");
  const BoundFigures fk = figures(pcrlb(exact.epochs, matched_prior(true, true)), "H-7 biases-known");
  EXPECT_GT(fo.roll.rms, 1.1 * f.roll.rms);
  EXPECT_GT(fo.pitch.rms, 1.1 * f.pitch.rms);
  EXPECT_LT(fk.roll.rms, f.roll.rms);
  EXPECT_LT(fk.pitch.rms, f.pitch.rms);
  // Measured over 10 runs: EKF 0.674 / 0.857 deg (the 50-run MC test: 0.71 / 0.90), LKF with the
  // matched P0 0.556 / 0.708 deg. The matched bound is below the EKF, which is within 1.3x of it
  // (1.10 / 1.08; 1.27 / 1.26 of the biases-known bound); the filter-P0 bound is above the EKF
  // (1.13 / 1.16). The LKF is near the matched bound (0.91 / 0.89: the runs share one initial
  // bias, whose projection on the weak direction the prior only averages) and above the
  // biases-known bound, the one that holds at the simulated fixed initial bias.
  const McFigures mc = monte_carlo(exact.epochs, true, matched_prior(true, false));
  for (int i = 0; i < 2; ++i) {
    const double bound = i == 0 ? f.roll.rms : f.pitch.rms;
    const double bound_own = i == 0 ? fo.roll.rms : fo.pitch.rms;
    const double bound_known = i == 0 ? fk.roll.rms : fk.pitch.rms;
    EXPECT_LT(bound, 1.0) << "angle " << i;
    EXPECT_LT(bound, mc.ekf_rmse_deg(i)) << "angle " << i;
    EXPECT_LT(mc.ekf_rmse_deg(i), 1.3 * bound) << "angle " << i;
    EXPECT_GT(bound_own, 1.05 * mc.ekf_rmse_deg(i)) << "angle " << i;
    EXPECT_GT(mc.lkf_rmse_deg(i), 0.8 * bound) << "angle " << i;
    EXPECT_LT(mc.lkf_rmse_deg(i), 1.2 * bound) << "angle " << i;
    EXPECT_GT(mc.lkf_rmse_deg(i), bound_known) << "angle " << i;
  }
  // Position: the bound 0.0353 m RMS over the flight, the EKF 0.0357 m.
  EXPECT_LT(f.position_all.rms, mc.ekf_position_rmse_m);
  EXPECT_GT(f.position_all.rms, 0.9 * mc.ekf_position_rmse_m);
}

}  // namespace
}  // namespace quadnav::integration
