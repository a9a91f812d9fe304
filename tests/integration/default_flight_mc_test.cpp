// The full filter on the simulated default flight (sim::default_scenario, 60 s, six IR sensors),
// 50 Monte Carlo runs that differ only in the sensor seed (the flight flies on the truth, so every
// run has the same trajectory and errors can be averaged over runs per time). Issue 3 item 7.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <vector>

#include "flight_driver.hpp"
#include "numerics.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::integration {
namespace {

using estimation::kNavBiasP;
using estimation::kNavPhi;
using estimation::kNavPsi;
using estimation::kNavTheta;

constexpr int kRuns = 50;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

enum class Walks { kA2, kH7 };

// The default flight with sensor seed `seed`; H-7: the bias walks of App. H-7 (1/10 of A-2's
// sigmas) in the sensors and in the filter's Q alike.
sim::Scenario scenario(std::uint64_t seed, Walks walks) {
  sim::Scenario sc = sim::default_scenario();
  sc.seed = seed;
  if (walks == Walks::kH7) {
    sc.sensors.gyro.bias_walk_sigma /= 10.0;
    sc.sensors.accel.bias_walk_sigma /= 10.0;
  }
  return sc;
}

replay::EstimateConfig full_config(Walks walks, estimation::FilterEngine engine = estimation::FilterEngine::kEkf,
                                   estimation::FullFormulation formulation = estimation::FullFormulation::kEuler) {
  replay::EstimateConfig cfg;
  cfg.filter = replay::FilterKind::kFull;
  cfg.full_tuning.engine = engine;
  cfg.full_tuning.formulation = formulation;
  if (walks == Walks::kH7) {
    cfg.full_tuning.gyro_bias_walk_var /= 100.0;  // H-7: 0.0008, 0.0008, 0.0003
    cfg.full_tuning.acc_bias_walk_var /= 100.0;   // H-7: 0.01
  }
  return cfg;
}

double rmse_of(const replay::EstimateSummary& s, const std::string& name) {
  for (const auto& r : s.rmse) {
    if (r.name == name) return r.rmse;
  }
  ADD_FAILURE() << "no RMSE for " << name;
  return 0.0;
}

struct McResult {
  std::vector<double> per_time_anees;  // over runs, at each snapshot time
  double grand_anees{0.0};
  math::Interval per_time_bounds;
  double inside_fraction{0.0};
  double position_rmse_m{0.0};        // RMS over runs of run_estimate's 3-D position RMSE
  Eigen::Vector3d attitude_rmse_rad{0, 0, 0};   // per angle, over runs and times
  Eigen::Vector3d attitude_sigma_rad{0, 0, 0};  // RMS of the filter's sigma, same samples
  double gyro_bias_within_3sigma{0.0};          // fraction of (run, time > 30 s, axis)
  Eigen::Vector2d ahrs_mean_error_rad{0, 0};  // roll, pitch after 5 s, over runs and times
  Eigen::Vector2d full_mean_error_rad{0, 0};
  double ahrs_roll_pitch_rmse_rad{0.0};
  double full_roll_pitch_rmse_rad{0.0};
  // Per kind (mag, X1..Z2): the mean NIS over every run's accepted and rejected samples, its 95 %
  // interval for that many samples of its dof, and the samples.
  std::vector<double> mean_nis;
  std::vector<math::Interval> nis_bounds;
  std::vector<std::uint64_t> nis_samples;
};

McResult monte_carlo(Walks walks, bool with_ahrs, estimation::FilterEngine engine = estimation::FilterEngine::kEkf,
                     estimation::FullFormulation formulation = estimation::FullFormulation::kEuler) {
  McResult out;
  const replay::EstimateConfig cfg = full_config(walks, engine, formulation);
  replay::EstimateConfig ahrs_cfg;
  ahrs_cfg.filter = replay::FilterKind::kAhrs;
  if (walks == Walks::kH7) ahrs_cfg.ahrs_tuning.gyro_bias_walk_var /= 100.0;
  std::vector<double> nees_sum;
  double pos_sq = 0.0, ahrs_sq = 0.0, full_sq = 0.0;
  Eigen::Vector3d att_sq(0, 0, 0), sig_sq(0, 0, 0);
  double att_n = 0.0, bias_in = 0.0, bias_n = 0.0;
  Eigen::Vector2d ahrs_mean(0, 0), full_mean(0, 0);
  double mean_n = 0.0;
  // Signed mean roll/pitch error of an estimate.csv after 5 s (column of phi given).
  const auto add_mean = [](const replay::EstimateRun& e, const records::ReferenceLog& truth,
                           std::size_t phi_col, Eigen::Vector2d& sum) {
    double n = 0.0;
    for (const auto& row : e.rows) {
      if (row[0] < 5.0) continue;
      const records::ReferenceRow* ref = truth.at(math::to_microseconds(row[0]));
      if (ref == nullptr) continue;
      for (int i = 0; i < 2; ++i) sum(i) += math::wrap_pi(row[phi_col + static_cast<std::size_t>(i)] - (*ref->euler_rad)(i));
      n += 1.0;
    }
    return n;
  };
  for (int run = 0; run < kRuns; ++run) {
    const sim::FlightLog flight = sim::fly_in_memory(scenario(1000 + static_cast<std::uint64_t>(run), walks));
    // run_estimate scores the run (what `quadnav estimate` reports) and, through its observer,
    // keeps P at the truth times for NEES per time (snapshots every 0.1 s).
    replay::EstimateRun est;
    const FullRun fr = run_full(flight.sensors, cfg, flight.truth, 10, nullptr, &est);
    pos_sq += est.summary.position_rmse_m * est.summary.position_rmse_m;
    if (out.mean_nis.empty()) {
      out.mean_nis.assign(est.summary.measurements.size(), 0.0);
      out.nis_samples.assign(est.summary.measurements.size(), 0);
      out.nis_bounds.resize(est.summary.measurements.size());
    }
    for (std::size_t k = 0; k < est.summary.measurements.size() && k < out.mean_nis.size(); ++k) {
      const replay::KindStats& ks = est.summary.measurements[k];
      const std::uint64_t n = ks.accepted + ks.rejected;
      out.mean_nis[k] += ks.mean_nis * static_cast<double>(n);
      out.nis_samples[k] += n;
      if (ks.dof > 0 && out.nis_samples[k] > 0) {
        out.nis_bounds[k] = math::chi2_average_interval(0.95, ks.dof, static_cast<int>(out.nis_samples[k]));
      }
    }
    const double rp_full = std::hypot(rmse_of(est.summary, "phi_rad"), rmse_of(est.summary, "theta_rad"));
    full_sq += rp_full * rp_full;
    if (with_ahrs) {
      const replay::EstimateRun ahrs = replay::run_estimate(flight.sensors, ahrs_cfg, &flight.truth);
      const double rp = std::hypot(rmse_of(ahrs.summary, "phi_rad"), rmse_of(ahrs.summary, "theta_rad"));
      ahrs_sq += rp * rp;
      mean_n += add_mean(ahrs, flight.truth, 1, ahrs_mean);
      add_mean(est, flight.truth, 1 + kNavPhi, full_mean);
    }
    if (run == 0) {  // the observer saw the rows estimate.csv holds
      const std::vector<double>& last = est.rows.back();
      for (int i = 0; i < 15; ++i) {
        EXPECT_EQ(fr.final_state(i), last[static_cast<std::size_t>(1 + i)]) << "state " << i;
      }
    }
    if (nees_sum.empty()) nees_sum.assign(fr.snapshots.size(), 0.0);
    EXPECT_EQ(nees_sum.size(), fr.snapshots.size());
    for (std::size_t k = 0; k < fr.snapshots.size() && k < nees_sum.size(); ++k) {
      const FullSnapshot& s = fr.snapshots[k];
      nees_sum[k] += math::nees(s.error, s.P);
      const double t_s = static_cast<double>(s.time_us) * 1e-6;
      if (t_s >= 5.0) {  // attitude after the first 5 s (convergence of the initial tilt)
        for (int i = 0; i < 3; ++i) {
          att_sq(i) += s.error(kNavPhi + i) * s.error(kNavPhi + i);
          sig_sq(i) += s.P(kNavPhi + i, kNavPhi + i);
        }
        att_n += 1.0;
      }
      if (t_s >= 30.0) {
        for (int i = 0; i < 3; ++i) {
          const int j = kNavBiasP + i;
          bias_in += std::abs(s.error(j)) <= 3.0 * std::sqrt(s.P(j, j)) ? 1.0 : 0.0;
          bias_n += 1.0;
        }
      }
    }
  }
  out.per_time_bounds = math::chi2_average_interval(0.95, 15, kRuns);
  double inside = 0.0, grand = 0.0;
  for (double v : nees_sum) {
    const double a = v / kRuns;
    out.per_time_anees.push_back(a);
    grand += a;
    inside += out.per_time_bounds.contains(a) ? 1.0 : 0.0;
  }
  out.grand_anees = grand / static_cast<double>(nees_sum.size());
  out.inside_fraction = inside / static_cast<double>(nees_sum.size());
  out.position_rmse_m = std::sqrt(pos_sq / kRuns);
  out.attitude_rmse_rad = (att_sq / att_n).cwiseSqrt();
  out.attitude_sigma_rad = (sig_sq / att_n).cwiseSqrt();
  out.gyro_bias_within_3sigma = bias_in / bias_n;
  out.ahrs_roll_pitch_rmse_rad = std::sqrt(ahrs_sq / kRuns);
  if (mean_n > 0.0) {
    out.ahrs_mean_error_rad = ahrs_mean / mean_n;
    out.full_mean_error_rad = full_mean / mean_n;
  }
  out.full_roll_pitch_rmse_rad = std::sqrt(full_sq / kRuns);
  for (std::size_t k = 0; k < out.mean_nis.size(); ++k) {
    if (out.nis_samples[k] > 0) out.mean_nis[k] /= static_cast<double>(out.nis_samples[k]);
  }
  std::printf("%s, %s walks, %d runs: ANEES grand %.2f, per time inside [%.2f, %.2f] at %.1f %% of %zu times\n"
              "  position RMSE %.4f m; roll/pitch/yaw RMSE %.3f %.3f %.3f deg, RMS sigma %.3f %.3f %.3f deg\n"
              "  gyro bias within 3 sigma after 30 s: %.2f %%\n",
              formulation == estimation::FullFormulation::kMekf
                  ? (engine == estimation::FilterEngine::kEkf ? "error-state EKF" : "error-state UKF")
                  : (engine == estimation::FilterEngine::kEkf ? "EKF" : "UKF"),
              walks == Walks::kA2 ? "A-2" : "H-7", kRuns,
              out.grand_anees, out.per_time_bounds.lower,
              out.per_time_bounds.upper, 100.0 * out.inside_fraction, nees_sum.size(), out.position_rmse_m,
              kRadToDeg * out.attitude_rmse_rad(0), kRadToDeg * out.attitude_rmse_rad(1),
              kRadToDeg * out.attitude_rmse_rad(2), kRadToDeg * out.attitude_sigma_rad(0),
              kRadToDeg * out.attitude_sigma_rad(1), kRadToDeg * out.attitude_sigma_rad(2),
              100.0 * out.gyro_bias_within_3sigma);
  std::printf("  mean NIS over the runs:");
  for (std::size_t k = 0; k < out.mean_nis.size(); ++k) {
    std::printf(" %.3f [%.3f, %.3f]", out.mean_nis[k], out.nis_bounds[k].lower, out.nis_bounds[k].upper);
  }
  std::printf("\n");
  if (with_ahrs) {
    std::printf("  roll/pitch RMSE AHRS %.3f deg, full %.3f deg (factor %.2f); mean error after 5 s "
                "AHRS [%.3f %.3f] deg, full [%.3f %.3f] deg\n",
                kRadToDeg * out.ahrs_roll_pitch_rmse_rad, kRadToDeg * out.full_roll_pitch_rmse_rad,
                out.ahrs_roll_pitch_rmse_rad / out.full_roll_pitch_rmse_rad,
                kRadToDeg * out.ahrs_mean_error_rad(0), kRadToDeg * out.ahrs_mean_error_rad(1),
                kRadToDeg * out.full_mean_error_rad(0), kRadToDeg * out.full_mean_error_rad(1));
  }
  return out;
}

// Issue 3 item 7 on the H-7 walks: consistent, < 5 cm, < 1 deg, RMSE/sigma in [0.85, 1.15], biases
// within 3 sigma.
void expect_item7_h7(const McResult& r) {
  EXPECT_TRUE(r.per_time_bounds.contains(r.grand_anees)) << r.grand_anees;
  // Per time the 50-run average is inside at 76.6 % of the 598 times (95 % if exactly consistent;
  // neighbouring times are correlated, so the fraction itself varies a lot).
  EXPECT_GE(r.inside_fraction, 0.70);
  EXPECT_LT(r.position_rmse_m, 0.05);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(r.attitude_rmse_rad(i) * kRadToDeg, 1.0) << "angle " << i;
    EXPECT_GT(r.attitude_rmse_rad(i), 0.85 * r.attitude_sigma_rad(i)) << "angle " << i;
    EXPECT_LT(r.attitude_rmse_rad(i), 1.15 * r.attitude_sigma_rad(i)) << "angle " << i;
  }
  EXPECT_GE(r.gyro_bias_within_3sigma, 0.97);
}

TEST(DefaultFlightMonteCarlo, H7WalksConsistentSubDegreeAttitude) {
  const McResult r = monte_carlo(Walks::kH7, true);
  expect_item7_h7(r);
  // The thesis's finding (6-3-3, 6-4-3) does NOT reproduce with the H-7 walks (it does with the
  // A-2 walks, below): the flight is gentle, the 1/10 walk keeps the accelerometer bias near its
  // 1-bit start and the A-2 field is horizontal, so the magnetometer fixes one tilt axis and the
  // AHRS's static model is nearly right; the full filter, which must separate tilt from an unknown
  // bias (prior 0.2 m/s^2), is worse. Measured AHRS / full = 0.77 (0.92 vs 1.20 deg).
  const double factor = r.ahrs_roll_pitch_rmse_rad / r.full_roll_pitch_rmse_rad;
  EXPECT_GT(factor, 0.6);
  EXPECT_LT(factor, 0.95);
}

TEST(DefaultFlightMonteCarlo, A2WalksThesisFindingAndAttitudeAgainstSigma) {
  const McResult r = monte_carlo(Walks::kA2, true);
  EXPECT_LT(r.position_rmse_m, 0.05);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(r.attitude_rmse_rad(i), 0.9 * r.attitude_sigma_rad(i)) << "angle " << i;
    EXPECT_LT(r.attitude_rmse_rad(i), 1.25 * r.attitude_sigma_rad(i)) << "angle " << i;
  }
  EXPECT_GE(r.gyro_bias_within_3sigma, 0.97);
  // The thesis's finding (6-3-3, App. H-1: the full filter's angles "much more accurate" than the
  // AHRS's, whose static accelerometer model takes the walking accelerometer bias for tilt)
  // reproduces with the A-2 walks: measured AHRS 3.51 deg vs full 2.49 deg roll/pitch RMSE, a
  // factor 1.41.
  const double factor = r.ahrs_roll_pitch_rmse_rad / r.full_roll_pitch_rmse_rad;
  EXPECT_GT(factor, 1.2);
  EXPECT_LT(factor, 1.7);
  // Measured: overconfident, grand ANEES 17.6 (per time inside the 95 % interval at 39 % of the
  // times). The excess lies along the tilt about the horizontal field axis traded against the
  // horizontal acc bias, the direction the magnetometer cannot see and the IR ranges see only to
  // second order; it grows with the noise level (all noises, Q and R scaled by 0.1: ANEES 15.6,
  // by 2: 21.9), so it is the EKF's linearisation error there (docs/estimation.md, "Open points").
  // Asserted as measured.
  EXPECT_GT(r.grand_anees, 16.0);
  EXPECT_LT(r.grand_anees, 20.0);
}

// The unscented engine with the A-2 walks: consistent (grand ANEES inside its interval), < 5 cm,
// RMSE/sigma in [0.9, 1.1], biases within 3 sigma.
void expect_unscented_a2(const McResult& r) {
  EXPECT_TRUE(r.per_time_bounds.contains(r.grand_anees)) << r.grand_anees;
  EXPECT_LT(r.position_rmse_m, 0.05);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(r.attitude_rmse_rad(i), 0.9 * r.attitude_sigma_rad(i)) << "angle " << i;
    EXPECT_LT(r.attitude_rmse_rad(i), 1.1 * r.attitude_sigma_rad(i)) << "angle " << i;
  }
  EXPECT_GE(r.gyro_bias_within_3sigma, 0.97);
}

TEST(DefaultFlightMonteCarlo, UnscentedA2WalksConsistent) {
  expect_unscented_a2(monte_carlo(Walks::kA2, false, estimation::FilterEngine::kUkf));
}

TEST(DefaultFlightMonteCarlo, UnscentedH7WalksConsistentSubDegreeAttitude) {
  expect_item7_h7(monte_carlo(Walks::kH7, false, estimation::FilterEngine::kUkf));
}

// The error-state formulation on the unscented engine (issue 15 item 1), A-2 walks: the Euler
// view it shows passes the Euler UKF's test, and every IR sensor's mean NIS over the 50 runs (~4200
// samples each) lies inside its 95 % interval. The magnetometer's does not, on either formulation:
// H-1's R is larger than the simulated sensor's noise (measured mean NIS 2.00 here, 1.99 on the
// Euler UKF, of 3 dof), asserted as measured.
TEST(DefaultFlightMonteCarlo, ErrorStateUnscentedA2WalksConsistent) {
  const McResult r = monte_carlo(Walks::kA2, false, estimation::FilterEngine::kUkf, estimation::FullFormulation::kMekf);
  expect_unscented_a2(r);
  ASSERT_EQ(r.mean_nis.size(), static_cast<std::size_t>(estimation::kFullKinds));
  for (int s = 0; s < 6; ++s) {
    const auto k = static_cast<std::size_t>(estimation::ir_kind(s));
    EXPECT_TRUE(r.nis_bounds[k].contains(r.mean_nis[k])) << "IR sensor " << s << ": " << r.mean_nis[k];
  }
  EXPECT_GT(r.mean_nis[estimation::kFullMag], 1.8);
  EXPECT_LT(r.mean_nis[estimation::kFullMag], 2.2);
}

TEST(DefaultFlight, WithX1Y1Z1TheWeakestDirectionDoesNotShrink) {
  // Along the flight, v(t) = the weakest direction of W (6-19) with X1-Y1-Z1 at the true state and
  // the IMU sample (rank 14 at every sample): the horizontal accelerometer bias with the tilt that
  // hides it. With X1-Y1-Z1 sqrt(v^T P v) never falls below its start (A-2 walks); with six sensors
  // it does, and it ends lower. Measured: min/first 1.000 vs 0.941, end 0.350 vs 0.296.
  // (With the H-7 walks both fall, 0.60 vs 0.50: the yaw leg turns v, so what is unobservable at
  // each instant is observable over the flight; docs/estimation.md.)
  const sim::FlightLog flight = sim::fly_in_memory(scenario(7, Walks::kA2));
  const estimation::IrMask three = estimation::parse_ir_mask("X1,Y1,Z1");
  replay::EstimateConfig cfg = full_config(Walks::kA2);
  double ratio[2] = {0.0, 0.0};
  double end_sigma[2] = {0.0, 0.0};
  int idx = 0;
  for (estimation::IrMask mask : {three, estimation::kAllIr}) {
    cfg.ir = mask;
    const FullRun fr = run_full(flight.sensors, cfg, flight.truth, 100);  // every 1 s
    ASSERT_GT(fr.snapshots.size(), 50u);
    double first = 0.0, min_ratio = 1e9, last = 0.0;
    for (std::size_t k = 0; k < fr.snapshots.size(); ++k) {
      const FullSnapshot& s = fr.snapshots[k];
      const estimation::ObservabilityReport rep =
          estimation::full_observability(cfg.full_setup, s.truth, s.imu, three);
      ASSERT_EQ(rep.rank, 14) << "t " << s.time_us;
      const Eigen::VectorXd v = rep.weakest_direction;
      const double sigma = std::sqrt(v.dot(s.P * v));
      if (k == 0) first = sigma;
      min_ratio = std::min(min_ratio, sigma / first);
      last = sigma;
    }
    ratio[idx] = min_ratio;
    end_sigma[idx++] = last;
    std::printf("weakest-direction sigma, %s: first %.3f, min over the flight / first %.3f, end %.3f\n",
                estimation::ir_mask_name(mask).c_str(), first, min_ratio, last);
  }
  EXPECT_GT(ratio[0], 0.98);
  EXPECT_LT(ratio[1], 0.97);
  EXPECT_GT(end_sigma[0], 1.1 * end_sigma[1]);
}

}  // namespace
}  // namespace quadnav::integration
