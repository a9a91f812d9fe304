// Estimation benchmarks (issue 3 item 9, issue 15 items 1, 8): one full-filter step (predict + 3
// magnetometer + 6 IR scalar updates; Euler or error state, EKF or UKF), one AHRS step (Euler and
// error-state), and a naive dense implementation of the same full step (dynamic-size Eigen, full
// matrix products, Pade expm of the 30 x 30 Van Loan block each step, one batch 9-row Joseph
// update) for comparison. Run with --benchmark_repetitions=10 and read the median.

#include <benchmark/benchmark.h>

#include <cstdint>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/math/linalg.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"

namespace {

using namespace quadnav;
using namespace quadnav::estimation;

constexpr std::uint64_t kStepUs = 2625;  // 381 Hz, the thesis's filter rate (5-4-1)

struct Scene {
  FullSetup setup;
  NavModel::StateVector truth;
  Eigen::Matrix3d R;
  Eigen::Vector3d gyro, acc, mag;
  std::array<double, 6> ranges{};
  Scene() {
    truth << 1.7, 2.2, -1.8, 0.0, 0.0, 0.0, 0.1, -0.05, 0.08, 0.12, -0.08, 0.25, 0.02, -0.03, 0.015;
    R = math::dcm_from_euler(truth(kNavPhi), truth(kNavTheta), truth(kNavPsi));
    gyro = truth.segment<3>(kNavBiasP);
    acc = math::specific_force_at_rest(R, setup.gravity_m_s2) + truth.segment<3>(kNavBiasAx);
    mag = R.transpose() * setup.reference_ned();
    for (int s = 0; s < 6; ++s) {
      const auto sensor = static_cast<math::IrSensor>(s);
      ranges[static_cast<std::size_t>(s)] =
          math::ir_range_to_wall(setup.room, ir_own_wall(sensor), sensor,
                                 Eigen::Vector3d(truth.head<3>()), R,
                                 setup.ir_offsets_body_m[static_cast<std::size_t>(s)]);
    }
  }
  NavModel::StateMatrix initial_covariance() const {
    NavModel::StateMatrix P = NavModel::StateMatrix::Zero();
    P.diagonal().setConstant(0.01);
    return P;
  }
};

// One full step per iteration: predict, the magnetometer, the six IR ranges.
void full_steps(benchmark::State& state, FullFilter& filter, const Scene& scene) {
  filter.initialise(0, scene.truth, scene.initial_covariance());
  std::uint64_t t = 0;
  for (auto _ : state) {
    t += kStepUs;
    filter.predict(t, scene.gyro, scene.acc);
    filter.update_mag(scene.mag);
    for (int s = 0; s < 6; ++s) filter.update_ir(s, scene.ranges[static_cast<std::size_t>(s)]);
    benchmark::DoNotOptimize(filter.covariance().data());
  }
}

// The share of the steps whose X1 update was taken (not rejected, skipped as ambiguous or invalid):
// 1 when the step timed is the whole one.
double x1_accepted_share(const FullFilter& filter, const benchmark::State& state) {
  return static_cast<double>(filter.stats(kFullIrX1).accepted) / static_cast<double>(state.iterations());
}

void BM_FullFilterStep(benchmark::State& state) {
  const Scene scene;
  FullFilter filter(scene.setup);
  full_steps(state, filter, scene);
  state.counters["series_terms"] = filter.engine().last_series_terms();
}
BENCHMARK(BM_FullFilterStep);

// The same step on the unscented engine (FullTuning::engine = kUkf): 31 sigma points through the
// prediction and through each of the seven updates (mag as one 3-D update, six IR).
void BM_FullFilterStepUnscented(benchmark::State& state) {
  const Scene scene;
  FullTuning tuning;
  tuning.engine = FilterEngine::kUkf;
  FullFilter filter(scene.setup, tuning);
  full_steps(state, filter, scene);
  state.counters["ambiguous"] = static_cast<double>(filter.stats(kFullIrX1).ambiguous);
}
BENCHMARK(BM_FullFilterStepUnscented);

// The same step on the error-state formulation of issue 15 (`full.formulation: mekf`: the
// nominal state and quaternion outside the filter, its 15-state error inside, exact IR rays).
void BM_FullFilterStepErrorState(benchmark::State& state) {
  const Scene scene;
  FullTuning tuning;
  tuning.formulation = FullFormulation::kMekf;
  FullFilter filter(scene.setup, tuning);
  full_steps(state, filter, scene);
  state.counters["ir_x1_accepted_share"] = x1_accepted_share(filter, state);
}
BENCHMARK(BM_FullFilterStepErrorState);

// The error-state step on the unscented engine (`full: {formulation: mekf, engine: ukf}`): 31
// sigma points of the 15-state error through NavMekfModel::derivative in the prediction and
// through each of the seven updates, the error mean moved into the nominal after each.
void BM_FullFilterStepErrorStateUnscented(benchmark::State& state) {
  const Scene scene;
  FullTuning tuning;
  tuning.formulation = FullFormulation::kMekf;
  tuning.engine = FilterEngine::kUkf;
  FullFilter filter(scene.setup, tuning);
  full_steps(state, filter, scene);
  state.counters["ir_x1_accepted_share"] = x1_accepted_share(filter, state);
  state.counters["ambiguous"] = static_cast<double>(filter.stats(kFullIrX1).ambiguous);
  state.counters["root_fallbacks"] = static_cast<double>(filter.error_state_unscented_engine().root_fallbacks());
}
BENCHMARK(BM_FullFilterStepErrorStateUnscented);

void BM_FullFilterPredict(benchmark::State& state) {
  const Scene scene;
  FullFilter filter(scene.setup);
  filter.initialise(0, scene.truth, scene.initial_covariance());
  std::uint64_t t = 0;
  for (auto _ : state) {
    t += kStepUs;
    filter.predict(t, scene.gyro, scene.acc);
    benchmark::DoNotOptimize(filter.covariance().data());
  }
}
BENCHMARK(BM_FullFilterPredict);

// One AHRS step per iteration: predict, the accelerometer, the magnetometer.
void ahrs_steps(benchmark::State& state, const AhrsTuning& tuning) {
  const AhrsSetup setup;
  AhrsFilter filter(setup, tuning);
  const Eigen::Matrix3d R = math::dcm_from_euler(0.12, -0.08, 0.25);
  const Eigen::Vector3d acc = math::specific_force_at_rest(R, setup.gravity_m_s2);
  const Eigen::Vector3d mag = R.transpose() * setup.reference_ned();
  AhrsModel::StateVector x;
  x << 0.12, -0.08, 0.25, 0.0, 0.0, 0.0;
  filter.initialise(0, x, AhrsModel::StateMatrix::Identity() * 0.01);
  std::uint64_t t = 0;
  for (auto _ : state) {
    t += kStepUs;
    filter.predict(t, Eigen::Vector3d::Zero());
    filter.update_accel(acc);
    filter.update_mag(mag);
    benchmark::DoNotOptimize(filter.covariance().data());
  }
}

// The thesis's Euler AHRS (6-3) with the 3-D magnetometer.
void BM_AhrsStep(benchmark::State& state) { ahrs_steps(state, AhrsTuning{}); }
BENCHMARK(BM_AhrsStep);

// The error-state (quaternion) AHRS of issue 15 (`ahrs.formulation: mekf`, which takes the
// magnetometer as a heading): the same step, with its Euler view of x and P refreshed each update.
void BM_AhrsStepErrorState(benchmark::State& state) {
  AhrsTuning tuning;
  tuning.formulation = AhrsFormulation::kMekf;
  tuning.mag_disturbance.heading_only = true;
  ahrs_steps(state, tuning);
}
BENCHMARK(BM_AhrsStepErrorState);

// The same with the Euler AHRS taking the magnetometer as a heading, the like-for-like comparison.
void BM_AhrsStepEulerHeading(benchmark::State& state) {
  AhrsTuning tuning;
  tuning.mag_disturbance.heading_only = true;
  ahrs_steps(state, tuning);
}
BENCHMARK(BM_AhrsStepEulerHeading);

// The same full step written the naive way.
void BM_FullFilterStepNaiveDense(benchmark::State& state) {
  const Scene scene;
  const FullTuning tuning;
  const NavModel model(tuning.noise_psd(), scene.setup.gravity_m_s2);
  NavModel::InputVector u;
  u << scene.gyro, scene.acc;
  Eigen::VectorXd x = scene.truth;
  Eigen::MatrixXd P = scene.initial_covariance();
  const Eigen::MatrixXd Qc = Eigen::MatrixXd(model.noise_psd().asDiagonal());
  const double dt = static_cast<double>(kStepUs) * 1e-6;
  Eigen::VectorXd z(9);
  z << scene.mag / scene.mag.norm(), Eigen::Map<const Eigen::Matrix<double, 6, 1>>(scene.ranges.data());
  Eigen::VectorXd r(9);
  r << tuning.mag_var, Eigen::Map<const Eigen::Matrix<double, 6, 1>>(tuning.ir_var_m2.data());
  const Eigen::MatrixXd R = Eigen::MatrixXd(r.asDiagonal());
  const FullFilter helper(scene.setup, tuning);
  const MagMeasurement<15, kNavPhi> mag(scene.setup.reference_ned(), tuning.mag_var, kFullMag);
  for (auto _ : state) {
    NavModel::StateMatrix Ff;
    NavModel::NoiseMatrix Gf;
    const NavModel::StateVector xf = x;
    model.jacobians(xf, u, Ff, Gf);
    const Eigen::MatrixXd F = Ff, G = Gf;
    x = x + Eigen::VectorXd(model.derivative(xf, u, NavModel::NoiseVector::Zero())) * dt;
    const math::DiscreteSystem<Eigen::Dynamic> d = math::van_loan_dynamic(F, G, Qc, dt);
    P = d.A * P * d.A.transpose() + d.Qd;
    // Stacked measurement: 3 mag + 6 IR.
    const NavModel::StateVector xs = x;
    Eigen::MatrixXd H(9, 15);
    Eigen::VectorXd h(9);
    Eigen::Vector3d hm;
    Eigen::Matrix<double, 3, 15> Hm;
    mag.evaluate(xs, hm, Hm);
    H.topRows(3) = Hm;
    h.head(3) = hm;
    for (int s = 0; s < 6; ++s) {
      Eigen::Matrix<double, 1, 1> hi = Eigen::Matrix<double, 1, 1>::Zero();
      Eigen::Matrix<double, 1, 15> Hi = Eigen::Matrix<double, 1, 15>::Zero();
      if (!helper.ir_measurement(s).evaluate(xs, hi, Hi)) state.SkipWithError("IR undefined");
      H.row(3 + s) = Hi;
      h(3 + s) = hi(0);
    }
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(15, 15) - K * H;
    P = IKH * P * IKH.transpose() + K * R * K.transpose();
    P = 0.5 * (P + P.transpose());
    x = x + K * (z - h);
    benchmark::DoNotOptimize(P.data());
  }
}
BENCHMARK(BM_FullFilterStepNaiveDense);

}  // namespace

BENCHMARK_MAIN();
