// The onboard navigation filter (nav_filter.hpp, float, at 11.1 Hz) against the host
// full filter (estimation::FullFilter, thesis profile, every sample at 100 Hz) on the same
// simulated default flight (sim::default_scenario): state agreement, RMSE against the truth, and
// the 15-state NEES over seeded runs. The onboard filter starts from the host's initial estimate
// and covariance, takes the IMU as increments summed over each navigation period (the held
// samples integrated, as the host's predictions hold them) and, per period, the latest
// the mean of each sensor's readings in the period (magnetometer, each IR range) with R / n and
// the prediction referred to their mean time (nav_filter.hpp, NavMeasurements).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/estimation/runner.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/onboard/nav_filter.hpp"

#include "nav_reference.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::onboard {
namespace {

using Vec3 = Eigen::Vector3d;
using Vec15 = Eigen::Matrix<double, 15, 1>;
using Mat15 = Eigen::Matrix<double, 15, 15>;
constexpr double kRadToDeg = 57.29577951308232;
// 11.1 Hz: 9 IMU periods, the multiple of the simulator's 10-ms IMU nearest to the AVR's 36 slots
// (94.3 ms, 10.60 Hz; scripts/avr-bench).
constexpr std::uint64_t kStepUs = 90000;
constexpr double kScoreAfterS = 5.0;

// A filter's estimate at one navigation step, in the error-state coordinates.
struct Snapshot {
  std::uint64_t time_us{0};
  Vec3 p, v, ba, bg;
  Eigen::Quaterniond q;
  Mat15 P;
};

Vec15 error_to_truth(const Snapshot& s, const records::ReferenceRow& t) {
  Vec15 e;
  e.segment<3>(kNavDp) = *t.position_ned_m - s.p;
  e.segment<3>(kNavDv) = *t.velocity_ned_m_s - s.v;
  e.segment<3>(kNavDba) = *t.acc_bias_m_s2 - s.ba;
  Eigen::Quaterniond dq = *t.q_ned_body * s.q.conjugate();
  if (dq.w() < 0) dq.coeffs() *= -1.0;
  const Eigen::AngleAxisd aa(dq);
  e.segment<3>(kNavDtheta) = aa.angle() * aa.axis();
  e.segment<3>(kNavDbg) = *t.gyro_bias_rad_s - s.bg;
  return e;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd((a * b.conjugate()).normalized()).angle();
}

Vec3 vec(const float v[3]) { return Vec3(static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2])); }

Snapshot onboard_snapshot(std::uint64_t t, const NavState& s) {
  Snapshot o;
  o.time_us = t;
  o.p = vec(s.x.p);
  o.v = vec(s.x.v);
  o.ba = vec(s.x.ba);
  o.bg = vec(s.x.bg);
  o.q = Eigen::Quaterniond(static_cast<double>(s.x.q[0]), static_cast<double>(s.x.q[1]), static_cast<double>(s.x.q[2]),
                           static_cast<double>(s.x.q[3]));
  for (std::uint8_t i = 0; i < 15; ++i) {
    for (std::uint8_t j = 0; j < 15; ++j) o.P(i, j) = static_cast<double>(s.P[nav_pidx(i, j)]);
  }
  return o;
}

struct FlightResult {
  std::vector<Snapshot> host, onboard;  // at the same navigation step times
  std::vector<records::ReferenceRow> truth;
  std::uint64_t ir_used{0}, mag_used{0};
  double nis_sum[7]{};  // X1..Z2, magnetometer (3 dof)
  int nis_n[7]{};
};

// average: each period's readings averaged (the default); else the latest reading of each sensor.
FlightResult fly(std::uint64_t seed, estimation::FullFormulation formulation, bool average = true) {
  sim::Scenario sc = sim::default_scenario();
  sc.seed = seed;
  const sim::FlightLog flight = sim::fly_in_memory(sc);
  replay::EstimateConfig cfg = replay::estimate_config_for(estimation::Profile::kThesis);
  cfg.filter = replay::FilterKind::kFull;
  cfg.full_tuning.formulation = formulation;

  FlightResult out;
  std::uint64_t t0 = 0;
  Snapshot init;
  std::vector<Snapshot> host_all;
  const auto observe = [&](const records::SensorSample* r, const estimation::FilterRunner& runner) {
    const auto& f = dynamic_cast<const estimation::FullRunner&>(runner).filter();
    Snapshot s;
    s.time_us = *f.time_us();
    s.p = f.state().segment<3>(estimation::kNavX);
    s.v = f.velocity_ned();
    s.ba = f.state().segment<3>(estimation::kNavBiasAx);
    s.bg = f.state().segment<3>(estimation::kNavBiasP);
    s.q = f.attitude();
    if (r == nullptr) {
      s.P = f.error_covariance();
      init = s;
      t0 = s.time_us;
      return;
    }
    if (r->time_us >= t0 && (r->time_us - t0) % kStepUs == 0) {
      s.P = f.error_covariance();
      host_all.push_back(s);
    }
  };
  replay::run_estimate(flight.sensors, cfg, &flight.truth, observe);

  // The onboard filter from the host's initial estimate.
  NavParams prm;
  const Vec3 m = cfg.full_setup.reference_ned();
  for (int i = 0; i < 3; ++i) prm.mag_ned[i] = static_cast<float>(m(i));
  const NavNominal x0 = test::to_float_nominal(init.p, init.v, init.ba, init.q, init.bg);
  float P0[kNavPSize];
  for (std::uint8_t i = 0; i < 15; ++i) {
    for (std::uint8_t j = i; j < 15; ++j) P0[nav_pidx(i, j)] = static_cast<float>(init.P(i, j));
  }
  NavState nav;
  nav_init(nav, x0, P0);

  const std::vector<records::SensorSample>& rows = flight.sensors.rows;
  const records::SensorSample* held = nullptr;  // the IMU sample held since t_prev
  std::size_t i = 0;
  for (; i < rows.size() && rows[i].time_us <= t0; ++i) {
    if (rows[i].gyro_rad_s && rows[i].acc_m_s2) held = &rows[i];
  }
  NavImu imu;
  NavMeasurements meas;
  Vec3 last_mag = Vec3::Zero(), last_mag_gyro = Vec3::Zero();
  double last_mag_t = 0.0, last_ir[6] = {}, last_ir_t[6] = {};
  std::uint64_t t_prev = t0, next_step = t0 + kStepUs;
  const auto integrate_to = [&](std::uint64_t t) {
    if (held == nullptr || t <= t_prev) return;
    const double dt = static_cast<double>(t - t_prev) * 1e-6;
    for (int k = 0; k < 3; ++k) {
      imu.dtheta_rad[k] += static_cast<float>((*held->gyro_rad_s)(k) * dt);
      imu.dvel_m_s[k] += static_cast<float>((*held->acc_m_s2)(k) * dt);
    }
    imu.dt_s += static_cast<float>(dt);
    t_prev = t;
  };
  // Per sensor the sum of the period's readings and of their times (the mean and its age).
  Vec3 mag_sum = Vec3::Zero(), mag_gyro = Vec3::Zero();  // mag_gyro: the gyro integral at each reading
  double mag_t = 0.0, ir_sum[6] = {}, ir_t[6] = {};
  int mag_n = 0, ir_n[6] = {};
  const auto collect = [&](const records::SensorSample& r) {
    const double t = static_cast<double>(r.time_us) * 1e-6;
    if (r.mag) {
      mag_sum += *r.mag;
      mag_gyro += vec(imu.dtheta_rad);
      mag_t += t;
      ++mag_n;
    }
    for (int k = 0; k < 6; ++k) {
      if (!r.ir_m[static_cast<std::size_t>(k)]) continue;
      ir_sum[k] += *r.ir_m[static_cast<std::size_t>(k)];
      ir_t[k] += t;
      ++ir_n[k];
    }
  };
  const auto step = [&]() {
    const double t_end = static_cast<double>(next_step) * 1e-6;
    if (mag_n > 0 && average) {
      for (int k = 0; k < 3; ++k) meas.mag[k] = static_cast<float>(mag_sum(k) / mag_n);
      meas.mag_count = static_cast<std::uint8_t>(mag_n);
      meas.mag_age_s = static_cast<float>(t_end - mag_t / mag_n);
      for (int k = 0; k < 3; ++k) {
        meas.mag_dtheta_rad[k] = static_cast<float>(static_cast<double>(imu.dtheta_rad[k]) - mag_gyro(k) / mag_n);
      }
    } else if (mag_n > 0) {
      for (int k = 0; k < 3; ++k) meas.mag[k] = static_cast<float>(last_mag(k));
      meas.mag_count = 1;
      meas.mag_age_s = static_cast<float>(t_end - last_mag_t);
      for (int k = 0; k < 3; ++k) {
        meas.mag_dtheta_rad[k] = static_cast<float>(static_cast<double>(imu.dtheta_rad[k]) - last_mag_gyro(k));
      }
    }
    for (int k = 0; k < 6; ++k) {
      if (ir_n[k] == 0) continue;
      if (average) {
        meas.ir_m[k] = static_cast<float>(ir_sum[k] / ir_n[k]);
        meas.ir_count[k] = static_cast<std::uint8_t>(ir_n[k]);
        meas.ir_age_s[k] = static_cast<float>(t_end - ir_t[k] / ir_n[k]);
      } else {
        meas.ir_m[k] = static_cast<float>(last_ir[k]);
        meas.ir_count[k] = 1;
        meas.ir_age_s[k] = static_cast<float>(t_end - last_ir_t[k]);
      }
      ++out.ir_used;
    }
    out.mag_used += meas.mag_count != 0 ? 1u : 0u;
    // nav_step's sequence, with each update's NIS kept.
    nav_predict(nav, prm, imu);
    if (meas.mag_count != 0 &&
        nav_update_mag(nav, prm, meas.mag, meas.mag_count, meas.mag_age_s, meas.mag_dtheta_rad) == NavUpdate::accepted) {
      out.nis_sum[6] += static_cast<double>(nav.last_nis);
      ++out.nis_n[6];
    }
    for (std::uint8_t k = 0; k < 6; ++k) {
      if (meas.ir_count[k] == 0) continue;
      if (nav_update_ir(nav, prm, k, meas.ir_m[k], meas.ir_count[k], meas.ir_age_s[k]) == NavUpdate::accepted) {
        out.nis_sum[k] += static_cast<double>(nav.last_nis);
        ++out.nis_n[k];
      }
    }
    nav_inject(nav);
    imu = NavImu{};
    meas = NavMeasurements{};
    mag_sum.setZero();
    mag_gyro.setZero();
    mag_t = 0.0;
    mag_n = 0;
    for (int k = 0; k < 6; ++k) {
      ir_sum[k] = ir_t[k] = 0.0;
      ir_n[k] = 0;
    }
    out.onboard.push_back(onboard_snapshot(next_step, nav));
    next_step += kStepUs;
  };
  for (; i < rows.size(); ++i) {
    const records::SensorSample& r = rows[i];
    while (next_step < r.time_us) {
      integrate_to(next_step);
      step();
    }
    integrate_to(r.time_us);
    collect(r);
    if (r.mag) {
      last_mag = *r.mag;
      last_mag_t = static_cast<double>(r.time_us) * 1e-6;
      last_mag_gyro = vec(imu.dtheta_rad);
    }
    for (int k = 0; k < 6; ++k) {
      if (!r.ir_m[static_cast<std::size_t>(k)]) continue;
      last_ir[k] = *r.ir_m[static_cast<std::size_t>(k)];
      last_ir_t[k] = static_cast<double>(r.time_us) * 1e-6;
    }
    if (r.time_us == next_step) step();
    if (r.gyro_rad_s && r.acc_m_s2) held = &r;
  }
  // Pair the steps with the host's estimate and the truth at the same times.
  std::size_t h = 0;
  std::vector<Snapshot> onboard;
  for (const Snapshot& o : out.onboard) {
    while (h < host_all.size() && host_all[h].time_us < o.time_us) ++h;
    if (h == host_all.size() || host_all[h].time_us != o.time_us) continue;
    const records::ReferenceRow* t = flight.truth.at(o.time_us, 0);
    if (t == nullptr) continue;
    onboard.push_back(o);
    out.host.push_back(host_all[h]);
    out.truth.push_back(*t);
  }
  out.onboard = onboard;
  return out;
}

// e^T P^-1 e by a plain Cholesky of the n x n block at `at` (false: not positive definite).
// Plain loops rather than Eigen's LDLT: one small function instead of its templates in this file.
bool normalised_square(const Mat15& P, const Vec15& e, int at, int n, double& out) {
  double L[15][15] = {};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = P(at + i, at + j);
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      if (i == j) {
        if (!(s > 0.0)) return false;
        L[i][i] = std::sqrt(s);
      } else {
        L[i][j] = s / L[j][j];
      }
    }
  }
  double z[15], sum = 0.0;
  for (int i = 0; i < n; ++i) {
    double s = e(at + i);
    for (int k = 0; k < i; ++k) s -= L[i][k] * z[k];
    z[i] = s / L[i][i];
    sum += z[i] * z[i];
  }
  out = sum;
  return true;
}

struct Scores {
  double pos_rmse_m{0}, att_rmse_deg{0}, tilt_rmse_deg{0}, yaw_rmse_deg{0}, nees{0};
  double block_nees[5]{0, 0, 0, 0, 0};  // p, v, ba, theta, bg (3 dof each, marginal)
  std::size_t not_positive{0};           // steps whose P is not positive definite
  std::size_t n{0};
};

Scores score(const std::vector<Snapshot>& est, const std::vector<records::ReferenceRow>& truth) {
  Scores s;
  for (std::size_t k = 0; k < est.size(); ++k) {
    if (static_cast<double>(est[k].time_us) * 1e-6 < kScoreAfterS) continue;
    const Vec15 e = error_to_truth(est[k], truth[k]);
    s.pos_rmse_m += e.segment<3>(kNavDp).squaredNorm();
    s.att_rmse_deg += e.segment<3>(kNavDtheta).squaredNorm();
    s.tilt_rmse_deg += e.segment<2>(kNavDtheta).squaredNorm();
    s.yaw_rmse_deg += e(kNavDtheta + 2) * e(kNavDtheta + 2);
    double q = 0.0;
    if (!normalised_square(est[k].P, e, 0, 15, q)) ++s.not_positive;
    s.nees += q;
    for (int b = 0; b < 5; ++b) {
      if (normalised_square(est[k].P, e, 3 * b, 3, q)) s.block_nees[b] += q;
    }
    ++s.n;
  }
  const double n = static_cast<double>(s.n);
  s.pos_rmse_m = std::sqrt(s.pos_rmse_m / n);
  s.att_rmse_deg = kRadToDeg * std::sqrt(s.att_rmse_deg / n);
  s.tilt_rmse_deg = kRadToDeg * std::sqrt(s.tilt_rmse_deg / n);
  s.yaw_rmse_deg = kRadToDeg * std::sqrt(s.yaw_rmse_deg / n);
  s.nees /= n;
  for (double& b : s.block_nees) b /= n;
  return s;
}

void print(const char* name, const Scores& s) {
  std::printf("  %-28s position %.4f m, attitude %.3f deg (tilt %.3f, yaw %.3f), mean NEES %.2f (%zu steps);"
              " per block (3 dof) p %.2f v %.2f ba %.2f theta %.2f bg %.2f\n", name,
              s.pos_rmse_m, s.att_rmse_deg, s.tilt_rmse_deg, s.yaw_rmse_deg, s.nees, s.n, s.block_nees[0],
              s.block_nees[1], s.block_nees[2], s.block_nees[3], s.block_nees[4]);
}

// Seed 1: the onboard filter at 11.1 Hz agrees with the host's error-state filter at 100 Hz, and
// its errors against the truth are close to the host's.
TEST(NavFilterFlight, AgreesWithTheHostErrorStateFilterOnTheDefaultFlight) {
  const FlightResult r = fly(1, estimation::FullFormulation::kMekf);
  ASSERT_GT(r.onboard.size(), 600u);  // 60 s at 11.1 Hz
  double dp2 = 0.0, dth2 = 0.0, dp_max = 0.0, dth_max = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < r.onboard.size(); ++k) {
    if (static_cast<double>(r.onboard[k].time_us) * 1e-6 < kScoreAfterS) continue;
    const double dp = (r.onboard[k].p - r.host[k].p).norm();
    const double dth = angle_between(r.onboard[k].q, r.host[k].q);
    dp2 += dp * dp;
    dth2 += dth * dth;
    dp_max = std::max(dp_max, dp);
    dth_max = std::max(dth_max, dth);
    ++n;
  }
  const double dp_rms = std::sqrt(dp2 / static_cast<double>(n));
  const double dth_rms_deg = kRadToDeg * std::sqrt(dth2 / static_cast<double>(n));
  const Scores on = score(r.onboard, r.truth), host = score(r.host, r.truth);
  std::printf("seed 1, onboard (11.1 Hz) vs host error-state filter (100 Hz), from %.0f s:\n", kScoreAfterS);
  std::printf("  onboard - host: position rms %.4f m (max %.4f), attitude rms %.3f deg (max %.3f)\n", dp_rms, dp_max,
              dth_rms_deg, kRadToDeg * dth_max);
  print("onboard vs truth:", on);
  print("host vs truth:", host);
  std::printf("  updates: %llu magnetometer, %llu IR\n", static_cast<unsigned long long>(r.mag_used),
              static_cast<unsigned long long>(r.ir_used));
  EXPECT_LT(dp_rms, 0.01);
  EXPECT_LT(dth_rms_deg, 1.0);
  EXPECT_LT(on.pos_rmse_m, 1.3 * host.pos_rmse_m);
  EXPECT_LT(on.att_rmse_deg, 1.3 * host.att_rmse_deg);
  EXPECT_EQ(on.not_positive, 0u);  // float, P - k c^T without Joseph: P stays positive definite
}

// The same flight against the thesis's own filter (Euler angles, 6-29): the onboard form is not
// the thesis's parametrisation, the estimates still agree.
TEST(NavFilterFlight, AgreesWithTheThesisEulerFilter) {
  const FlightResult r = fly(1, estimation::FullFormulation::kEuler);
  const Scores on = score(r.onboard, r.truth), host = score(r.host, r.truth);
  std::printf("seed 1, onboard vs the host Euler filter (6-29, thesis profile):\n");
  print("onboard vs truth:", on);
  print("host Euler vs truth:", host);
  EXPECT_LT(on.pos_rmse_m, 1.3 * host.pos_rmse_m);
  EXPECT_LT(on.att_rmse_deg, 1.3 * host.att_rmse_deg);
}

// Why the periods' readings are averaged: with the latest reading alone the onboard filter uses
// about a sixth of the 70-Hz IR ranges and an eighth of the magnetometer's samples.
TEST(NavFilterFlight, AveragingThePeriodsReadingsRecoversTheHostsAccuracy) {
  const FlightResult avg = fly(1, estimation::FullFormulation::kMekf, true);
  const FlightResult latest = fly(1, estimation::FullFormulation::kMekf, false);
  const Scores a = score(avg.onboard, avg.truth), l = score(latest.onboard, latest.truth), h = score(avg.host, avg.truth);
  std::printf("seed 1: averaged vs latest reading per period; mean NIS X1..Z2, mag (averaged / latest):");
  for (int k = 0; k < 7; ++k) {
    std::printf(" %.2f/%.2f", avg.nis_sum[k] / avg.nis_n[k], latest.nis_sum[k] / latest.nis_n[k]);
  }
  std::printf("\n");
  print("onboard, averaged:", a);
  print("onboard, latest only:", l);
  print("host (100 Hz):", h);
  EXPECT_LT(a.pos_rmse_m, 0.8 * l.pos_rmse_m);
  EXPECT_LT(a.yaw_rmse_deg, 0.8 * l.yaw_rmse_deg);
}

// NEES over seeded runs: the onboard covariance describes its errors as well as the host's does.
TEST(NavFilterFlight, NeesOverSeededRunsMatchesTheHost) {
  constexpr int kRuns = 4;
  double on_sum = 0.0, host_sum = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    const FlightResult r = fly(100 + static_cast<std::uint64_t>(run), estimation::FullFormulation::kMekf);
    const Scores on = score(r.onboard, r.truth), host = score(r.host, r.truth);
    on_sum += on.nees;
    host_sum += host.nees;
    EXPECT_EQ(on.not_positive, 0u) << "seed " << 100 + run;
    std::printf("seed %d: mean NEES onboard %.2f, host %.2f (15 dof); position RMSE %.4f / %.4f m, attitude %.3f / %.3f deg\n",
                100 + run, on.nees, host.nees, on.pos_rmse_m, host.pos_rmse_m, on.att_rmse_deg, host.att_rmse_deg);
  }
  const double on_anees = on_sum / kRuns, host_anees = host_sum / kRuns;
  std::printf("ANEES over %d runs: onboard %.2f, host %.2f\n", kRuns, on_anees, host_anees);
  EXPECT_GT(on_anees, 0.85 * host_anees);
  EXPECT_LT(on_anees, 1.15 * host_anees);
  EXPECT_LT(on_anees, 2.0 * 15);
}

}  // namespace
}  // namespace quadnav::onboard
