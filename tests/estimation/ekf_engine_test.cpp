// The EKF engine alone: Joseph update keeps P symmetric PD, sequential == batch, gating, invalid
// samples, discretisation variants, and Monte Carlo NEES/NIS consistency on a linear-Gaussian
// constant-velocity model simulated here.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "quadnav/estimation/ekf.hpp"
#include "quadnav/math/linalg.hpp"
#include "quadnav/math/statistics.hpp"
#include "linear_models.hpp"
#include "numerics.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {

// The instantiation linear_models.hpp declares extern (shared with ukf_engine_test.cpp).
template class Ekf<test::ConstantVelocityModel, 2>;
template UpdateResult Ekf<test::ConstantVelocityModel, 2>::update(const test::PositionMeasurement&,
                                                                   const Eigen::Vector2d&);
template UpdateResult Ekf<test::ConstantVelocityModel, 2>::update(const test::SpeedMeasurement&,
                                                                   const Eigen::Matrix<double, 1, 1>&);

namespace {

using test::ConstantVelocityModel;
using test::DenseMeasurement;
using test::PositionMeasurement;
using test::SpeedMeasurement;

using CvEkf = Ekf<ConstantVelocityModel, 2>;

Eigen::Matrix4d random_spd(std::mt19937_64& rng, math::NormalSampler& normal) {
  Eigen::Matrix4d A;
  for (int i = 0; i < 16; ++i) A(i) = normal(rng);
  return A * A.transpose() + 0.1 * Eigen::Matrix4d::Identity();
}

TEST(EkfEngine, JosephUpdateKeepsCovarianceSymmetricPositiveDefinite) {
  std::mt19937_64 rng(21);
  math::NormalSampler normal;
  for (int trial = 0; trial < 200; ++trial) {
    CvEkf ekf;
    // Badly scaled P (1e-6 .. 1e6) and a tiny R: where the simple form loses symmetry/PD.
    Eigen::Matrix4d P = random_spd(rng, normal);
    const Eigen::Vector4d scale(1e-3, 1e3, 1.0, 1e2);
    P = scale.asDiagonal() * P * scale.asDiagonal();
    ekf.reset(Eigen::Vector4d::Zero(), P);
    DenseMeasurement m;
    for (int i = 0; i < 12; ++i) m.H(i) = normal(rng);
    m.r = Eigen::Vector3d(1e-8, 1e-4, 1.0);
    ASSERT_EQ(ekf.update(m, Eigen::Vector3d(normal(rng), normal(rng), normal(rng))).status,
              UpdateStatus::kAccepted);
    const Eigen::Matrix4d& Pn = ekf.covariance();
    EXPECT_EQ((Pn - Pn.transpose()).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_GT(quadnav::test::min_symmetric_eigenvalue(Pn), 0.0) << "trial " << trial;
    // Information added: P_new <= P_old in the PSD order.
    EXPECT_GT(quadnav::test::min_symmetric_eigenvalue(P - Pn), -1e-9 * P.norm());
  }
}

TEST(EkfEngine, SequentialScalarUpdatesEqualTheBatchUpdate) {
  std::mt19937_64 rng(22);
  math::NormalSampler normal;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix4d P = random_spd(rng, normal);
    const Eigen::Vector4d x(normal(rng), normal(rng), normal(rng), normal(rng));
    DenseMeasurement m;
    for (int i = 0; i < 12; ++i) m.H(i) = normal(rng);
    m.r = Eigen::Vector3d(0.3, 0.1, 2.0);
    const Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
    EkfOptions seq, batch;
    batch.sequential_scalar_updates = false;
    CvEkf a(ConstantVelocityModel{}, seq), b(ConstantVelocityModel{}, batch);
    a.reset(x, P);
    b.reset(x, P);
    const UpdateResult ra = a.update(m, z);
    const UpdateResult rb = b.update(m, z);
    EXPECT_NEAR(ra.nis, rb.nis, 1e-9 * (1.0 + rb.nis));
    EXPECT_LT((a.state() - b.state()).norm(), 1e-9 * (1.0 + b.state().norm()));
    EXPECT_LT((a.covariance() - b.covariance()).norm(), 1e-9 * P.norm());
    // And both equal the textbook form K = P H^T S^-1, P = (I - K H) P.
    const Eigen::Matrix3d S = m.H * P * m.H.transpose() + Eigen::Matrix3d(m.r.asDiagonal());
    const Eigen::Matrix<double, 4, 3> K = P * m.H.transpose() * S.inverse();
    const Eigen::Matrix4d Pk = (Eigen::Matrix4d::Identity() - K * m.H) * P;
    EXPECT_LT((a.covariance() - Pk).norm(), 1e-9 * P.norm());
    EXPECT_LT((a.state() - (x + K * (z - m.H * x))).norm(), 1e-9 * (1.0 + x.norm()));
  }
}

TEST(EkfEngine, GateRejectsATenSigmaOutlierCountsItAndPassesNormalData) {
  std::mt19937_64 rng(23);
  math::NormalSampler normal;
  CvEkf ekf;
  ekf.set_gate(1, GateConfig{true, 0.999});
  EXPECT_NEAR(ekf.gate_threshold(1, 1), 10.827566170662733, 1e-9);
  const Eigen::Vector4d x_true(0.0, 1.0, 0.0, -0.4);
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity() * 0.01;
  int normal_rejected = 0;
  const int kSamples = 4000;
  for (int i = 0; i < kSamples; ++i) {
    ekf.reset(x_true + test::draw<4>(Eigen::Vector4d::Zero(), P, rng, normal), P);
    SpeedMeasurement m;
    const double z = 1.0 - 0.2 + std::sqrt(m.variance) * normal(rng);  // H x_true = 1 - 0.2
    if (ekf.update(m, Eigen::Matrix<double, 1, 1>(z)).status == UpdateStatus::kRejected) {
      ++normal_rejected;
    }
  }
  // P(reject) = 0.001: expect ~4 of 4000; far fewer than 20 unless the gate is wrong.
  EXPECT_LT(normal_rejected, 20);
  EXPECT_EQ(ekf.stats(1).rejected, static_cast<std::uint64_t>(normal_rejected));
  EXPECT_EQ(ekf.stats(1).accepted, static_cast<std::uint64_t>(kSamples - normal_rejected));
  // A 10-sigma outlier: rejected, counted, state unchanged.
  ekf.reset(x_true, P);
  SpeedMeasurement m;
  const double s = std::sqrt(m.variance + 0.01 * 1.25);  // sqrt(H P H^T + R)
  const UpdateResult r = ekf.update(m, Eigen::Matrix<double, 1, 1>(0.8 + 10.0 * s));
  EXPECT_EQ(r.status, UpdateStatus::kRejected);
  EXPECT_NEAR(r.nis, 100.0, 1e-9);
  EXPECT_EQ(ekf.stats(1).rejected, static_cast<std::uint64_t>(normal_rejected + 1));
  EXPECT_EQ(ekf.state(), x_true);
  // The gate is per kind: kind 0 (position) still accepts anything.
  PositionMeasurement pm;
  EXPECT_EQ(ekf.update(pm, Eigen::Vector2d(50.0, -50.0)).status, UpdateStatus::kAccepted);
  EXPECT_EQ(ekf.stats(0).rejected, 0u);
  // With the gate off the outlier goes in.
  ekf.set_gate(1, GateConfig{false, 0.999});
  ekf.reset(x_true, P);
  EXPECT_EQ(ekf.update(m, Eigen::Matrix<double, 1, 1>(0.8 + 10.0 * s)).status,
            UpdateStatus::kAccepted);
}

TEST(EkfEngine, NonFiniteSamplesAreCountedAsInvalidAndChangeNothing) {
  CvEkf ekf;
  ekf.reset(Eigen::Vector4d(1, 2, 3, 4), Eigen::Matrix4d::Identity());
  SpeedMeasurement m;
  EXPECT_EQ(ekf.update(m, Eigen::Matrix<double, 1, 1>(std::nan(""))).status,
            UpdateStatus::kInvalid);
  EXPECT_EQ(ekf.stats(1).invalid, 1u);
  EXPECT_EQ(ekf.state(), Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_THROW(ekf.predict(ConstantVelocityModel::InputVector::Zero(), 0.0), std::invalid_argument);
  EXPECT_THROW(ekf.predict(ConstantVelocityModel::InputVector::Constant(std::nan("")), 0.01),
               std::invalid_argument);
  EXPECT_THROW(ekf.set_gate(0, GateConfig{true, 1.0}), std::invalid_argument);
  EXPECT_THROW((void)ekf.stats(2), std::out_of_range);
}

TEST(EkfEngine, CovariancePredictionVariantsAgree) {
  // Double integrator: the exact Van Loan Qd is known in closed form. Series (default), Pade and
  // the thesis form (6-12, 6-13) with Q = Qc / dt.
  const double q = 0.5, dt = 0.02;
  const Eigen::Matrix4d P0 = Eigen::Vector4d(0.3, 0.2, 0.1, 0.4).asDiagonal();
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A(0, 1) = dt;
  A(2, 3) = dt;
  Eigen::Matrix2d qd;
  qd << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  Eigen::Matrix4d Qd = Eigen::Matrix4d::Zero();
  Qd.block<2, 2>(0, 0) = q * qd;
  Qd.block<2, 2>(2, 2) = q * qd;
  const Eigen::Matrix4d expected = A * P0 * A.transpose() + Qd;
  for (ExpmMethod method : {ExpmMethod::kAuto, ExpmMethod::kPade, ExpmMethod::kSeries}) {
    EkfOptions o;
    o.expm = method;
    CvEkf ekf(ConstantVelocityModel(q), o);
    ekf.reset(Eigen::Vector4d::Zero(), P0);
    ekf.predict(ConstantVelocityModel::InputVector::Zero(), dt);
    EXPECT_LT((ekf.covariance() - expected).cwiseAbs().maxCoeff(), 1e-15);
    o.discretisation = Discretisation::kThesis;
    CvEkf thesis(ConstantVelocityModel(q), o);
    thesis.reset(Eigen::Vector4d::Zero(), P0);
    thesis.predict(ConstantVelocityModel::InputVector::Zero(), dt);
    // W = [dt^2/2, dt]^T: W (q/dt) W^T = q [dt^3/4, dt^2/2; dt^2/2, dt]; differs in the (0,0) term.
    Eigen::Matrix4d thesis_expected = expected;
    thesis_expected(0, 0) += q * (dt * dt * dt / 4.0 - dt * dt * dt / 3.0);
    thesis_expected(2, 2) += q * (dt * dt * dt / 4.0 - dt * dt * dt / 3.0);
    EXPECT_LT((thesis.covariance() - thesis_expected).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(EkfEngine, EulerAndRk4StatePrediction) {
  // A model with x_dot = -x: Euler gives (1 - dt) x, RK4 e^{-dt} x to O(dt^5).
  struct Decay : ModelTraits<1, 1, 1> {
    StateVector derivative(const StateVector& x, const InputVector&, const NoiseVector&) const {
      return -x;
    }
    void jacobians(const StateVector&, const InputVector&, StateMatrix& F, NoiseMatrix& G) const {
      F(0, 0) = -1.0;
      G(0, 0) = 1.0;
    }
    NoiseVector noise_psd() const { return NoiseVector(0.0); }
    void normalise(StateVector&) const {}
  };
  const double dt = 0.1;
  EkfOptions euler, rk4;
  rk4.integrator = Integrator::kRk4;
  Ekf<Decay, 1> a(Decay{}, euler), b(Decay{}, rk4);
  a.reset(Decay::StateVector(1.0), Decay::StateMatrix(1.0));
  b.reset(Decay::StateVector(1.0), Decay::StateMatrix(1.0));
  a.predict(Decay::InputVector::Zero(), dt);
  b.predict(Decay::InputVector::Zero(), dt);
  EXPECT_DOUBLE_EQ(a.state()(0), 0.9);
  EXPECT_NEAR(b.state()(0), std::exp(-dt), 1e-7);
  EXPECT_NEAR(a.covariance()(0, 0), std::exp(-2.0 * dt), 1e-9);  // A = e^{F dt} (series, 1e-10)
}

// Monte Carlo consistency of the engine on the linear-Gaussian model: the truth is simulated
// with the exact discrete model (A, Qd from the closed form), measurements multi-rate.
TEST(EkfEngine, MonteCarloNeesAndNisAreConsistent) {
  constexpr int kRuns = 60;
  constexpr int kSteps = 300;
  const double dt = 0.05, q = 0.5;
  std::mt19937_64 rng(24);
  math::NormalSampler normal;
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A(0, 1) = dt;
  A(2, 3) = dt;
  Eigen::Matrix4d Qd = Eigen::Matrix4d::Zero();
  Eigen::Matrix2d qd;
  qd << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  Qd.block<2, 2>(0, 0) = q * qd;
  Qd.block<2, 2>(2, 2) = q * qd;
  const Eigen::Matrix4d P0 = Eigen::Vector4d(1.0, 0.5, 1.0, 0.5).asDiagonal();
  std::vector<double> nees_sum(kSteps, 0.0);
  std::vector<double> nis_pos_sum(kSteps, 0.0), nis_speed_sum(kSteps, 0.0);
  for (int run = 0; run < kRuns; ++run) {
    Eigen::Vector4d x = test::draw<4>(Eigen::Vector4d::Zero(), P0, rng, normal);
    CvEkf ekf{ConstantVelocityModel(q)};
    ekf.reset(Eigen::Vector4d::Zero(), P0);
    for (int k = 0; k < kSteps; ++k) {
      x = A * x + test::draw<4>(Eigen::Vector4d::Zero(), Qd, rng, normal);
      ekf.predict(ConstantVelocityModel::InputVector::Zero(), dt);
      PositionMeasurement pm;
      const Eigen::Vector2d z(x(0) + std::sqrt(pm.variance) * normal(rng),
                              x(2) + std::sqrt(pm.variance) * normal(rng));
      nis_pos_sum[k] += ekf.update(pm, z).nis;
      if (k % 3 == 0) {  // a second, slower sensor
        SpeedMeasurement sm;
        const double zs = x(1) + 0.5 * x(3) + std::sqrt(sm.variance) * normal(rng);
        nis_speed_sum[k] += ekf.update(sm, Eigen::Matrix<double, 1, 1>(zs)).nis;
      }
      nees_sum[k] += math::nees(Eigen::Vector4d(ekf.state() - x), ekf.covariance());
    }
  }
  const math::Interval nees_bounds = math::chi2_average_interval(0.95, 4, kRuns);
  const math::Interval pos_bounds = math::chi2_average_interval(0.95, 2, kRuns);
  const math::Interval speed_bounds = math::chi2_average_interval(0.95, 1, kRuns);
  int nees_in = 0, pos_in = 0, speed_in = 0, speed_n = 0;
  double nees_total = 0.0;
  for (int k = 0; k < kSteps; ++k) {
    nees_in += nees_bounds.contains(nees_sum[k] / kRuns);
    nees_total += nees_sum[k] / kRuns;
    pos_in += pos_bounds.contains(nis_pos_sum[k] / kRuns);
    if (k % 3 == 0) {
      speed_in += speed_bounds.contains(nis_speed_sum[k] / kRuns);
      ++speed_n;
    }
  }
  // 95 % intervals: expect ~95 % of the steps inside; a wrong Qd or K drops this far below.
  EXPECT_GT(nees_in, 0.88 * kSteps);
  EXPECT_GT(pos_in, 0.88 * kSteps);
  EXPECT_GT(speed_in, 0.88 * speed_n);
  // Grand average over all steps and runs: chi2(4 * runs * steps) / (runs * steps), with margin
  // for the correlation between steps.
  EXPECT_NEAR(nees_total / kSteps, 4.0, 0.25);
}

}  // namespace
}  // namespace quadnav::estimation
