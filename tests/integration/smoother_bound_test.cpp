// How far below the filter can roll/pitch go on the default flight with the App. A-2 walks if the
// estimate may also use the future? A Rauch-Tung-Striebel pass over the full filter's posteriors
// (the unscented engine forward, consistent there; backward linearised at each posterior:
// A = e^{F dt}, prior = Euler step and A P A^T + Qd by Van Loan, evaluated as the EKF does). A smoother uses strictly more data
// than any causal filter; if even it stays above 1 deg, issue 3 item 7's 1-deg target with the A-2
// walks is beyond what this flight's sensors carry under the model (docs/estimation.md, Open points).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <Eigen/Cholesky>

#include "flight_driver.hpp"
#include "numerics.hpp"
#include "quadnav/math/linalg.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::integration {
namespace {

using estimation::kNavPhi;
using estimation::NavModel;
using State = FullFilter::State;
using Covariance = FullFilter::Covariance;

struct Smoothed {
  std::vector<State> x;
  std::vector<Covariance> P;
};

Smoothed rts(const std::vector<StepRecord>& f, const NavModel& model) {
  const std::size_t n = f.size();
  Smoothed s{std::vector<State>(n), std::vector<Covariance>(n)};
  s.x[n - 1] = f[n - 1].x;
  s.P[n - 1] = f[n - 1].P;
  const NavModel::NoiseVector qc = model.noise_psd();
  const estimation::EkfOptions options;
  const double kSeriesTolerance = options.series_tolerance;
  const int kSeriesTerms = options.series_max_terms;
  for (std::size_t i = n - 1; i-- > 0;) {
    const double dt = static_cast<double>(f[i + 1].time_us - f[i].time_us) * 1e-6;
    const NavModel::InputVector& u = f[i + 1].imu_held;
    NavModel::StateMatrix F;
    NavModel::NoiseMatrix G;
    model.jacobians(f[i].x, u, F, G);
    // A = e^{F dt} and P_prior = A P A^T + Qd (Van Loan), by the series of the EKF's predict
    // (ExpmMethod::kAuto; Pade where they do not converge).
    Eigen::Matrix<double, 15, 15> A;
    Covariance P_prior = f[i].P;
    math::ThesisDiscreteSystem<15, 12> series;
    if (math::thesis_discretisation_series<15, 12>(F, G, qc, dt, kSeriesTolerance, kSeriesTerms, series) &&
        math::propagate_covariance_series<15>(P_prior, F, G * qc.asDiagonal() * G.transpose(), dt, kSeriesTolerance,
                                              kSeriesTerms).converged) {
      A = series.A;
    } else {
      const math::DiscreteSystem<15> d = math::van_loan<15, 12>(F, G, Eigen::Matrix<double, 12, 12>(qc.asDiagonal()), dt);
      A = d.A;
      P_prior = d.A * f[i].P * d.A.transpose() + d.Qd;
    }
    State x_prior = f[i].x + model.derivative(f[i].x, u, NavModel::NoiseVector::Zero()) * dt;  // (6-10)
    model.normalise(x_prior);
    // Smoother gain G_k = P_k A^T (P_prior)^-1.
    const Covariance gain = P_prior.ldlt().solve(A * f[i].P).transpose();
    s.x[i] = f[i].x + gain * wrapped_error(s.x[i + 1] - x_prior);
    model.normalise(s.x[i]);
    s.P[i] = f[i].P + gain * (s.P[i + 1] - P_prior) * gain.transpose();
    s.P[i] = (0.5 * (s.P[i] + s.P[i].transpose())).eval();
  }
  return s;
}

TEST(SmootherBound, A2WalksPitchStaysAboveOneDegreeEvenWithTheFuture) {
  constexpr int kRuns = 50;
  replay::EstimateConfig cfg;
  cfg.filter = replay::FilterKind::kFull;
  cfg.full_tuning.engine = estimation::FilterEngine::kUkf;
  const NavModel model(cfg.full_tuning.noise_psd(), cfg.full_setup.gravity_m_s2);
  Eigen::Vector2d filter_sq(0, 0), smooth_sq(0, 0), smooth_var(0, 0);
  double n = 0.0, nees = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    sim::Scenario sc = sim::default_scenario();
    sc.seed = 1000 + static_cast<std::uint64_t>(run);
    const sim::FlightLog flight = sim::fly_in_memory(sc);
    std::vector<StepRecord> steps;
    (void)run_full(flight.sensors, cfg, flight.truth, 10, &steps);
    ASSERT_GT(steps.size(), 5000u);
    const Smoothed s = rts(steps, model);
    // Every 0.1 s after 5 s, as the Monte Carlo tests score the filter.
    std::size_t tr = 0;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      if (steps[i].time_us % 100000 != 0 || steps[i].time_us < 5'000'000) continue;
      while (tr < flight.truth.rows.size() && flight.truth.rows[tr].time_us < steps[i].time_us) ++tr;
      if (tr >= flight.truth.rows.size() || flight.truth.rows[tr].time_us != steps[i].time_us) continue;
      const State truth = truth_state(flight.truth.rows[tr]);
      const State ef = wrapped_error(steps[i].x - truth);
      const State es = wrapped_error(s.x[i] - truth);
      for (int j = 0; j < 2; ++j) {
        filter_sq(j) += ef(kNavPhi + j) * ef(kNavPhi + j);
        smooth_sq(j) += es(kNavPhi + j) * es(kNavPhi + j);
        smooth_var(j) += s.P[i](kNavPhi + j, kNavPhi + j);
      }
      nees += math::nees(es, s.P[i]);
      n += 1.0;
    }
  }
  ASSERT_GT(n, 50.0 * 500.0);
  const double deg = 180.0 / std::numbers::pi;
  const Eigen::Vector2d filter_rmse = (filter_sq / n).cwiseSqrt() * deg;
  const Eigen::Vector2d smooth_rmse = (smooth_sq / n).cwiseSqrt() * deg;
  const Eigen::Vector2d smooth_sigma = (smooth_var / n).cwiseSqrt() * deg;
  std::printf("figure: A-2 walks, %d runs, roll/pitch RMSE after 5 s: UKF filter %.3f / %.3f deg; RTS smoother %.3f / "
              "%.3f deg (RMS sigma %.3f / %.3f deg, ANEES %.2f)\n",
              kRuns, filter_rmse(0), filter_rmse(1), smooth_rmse(0), smooth_rmse(1), smooth_sigma(0), smooth_sigma(1),
              nees / n);
  // The pass works: the future data lowers both errors (measured 1.42 / 1.89 -> 1.02 / 1.47 deg).
  EXPECT_LT(smooth_rmse(0), 0.8 * filter_rmse(0));
  EXPECT_LT(smooth_rmse(1), 0.8 * filter_rmse(1));
  // And pitch still does not reach 1 deg.
  EXPECT_GT(smooth_rmse(1), 1.1);
}

}  // namespace
}  // namespace quadnav::integration
