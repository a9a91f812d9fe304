// Matrix exponential and discretisation (quadnav/math/linalg.hpp).

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "numerics.hpp"
#include "quadnav/math/linalg.hpp"
#include "quadnav/math/statistics.hpp"

namespace quadnav::math {
namespace {

template <int N>
Eigen::Matrix<double, N, N> random_matrix(std::mt19937_64& rng, NormalSampler& normal, double scale) {
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < N * N; ++i) a(i) = scale * normal(rng);
  return a;
}

TEST(Expm, MatchesTheTaylorSeriesOverAllPadeDegreesAndScalings) {
  std::mt19937_64 rng(1);
  NormalSampler normal;
  // Norms from 1e-3 (degree 3) to ~100 (degree 13 with scaling).
  for (double scale : {1e-3, 0.02, 0.1, 0.3, 0.6, 2.0, 10.0}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Matrix<double, 6, 6> a = random_matrix<6>(rng, normal, scale);
      const Eigen::Matrix<double, 6, 6> e = expm(a);
      const Eigen::Matrix<double, 6, 6> t = expm_taylor(a);
      EXPECT_LT((e - t).norm(), 1e-11 * std::max(1.0, t.norm())) << "scale " << scale;
    }
  }
}

TEST(Expm, KnownClosedForms) {
  // Rotation generator: exp([[0, -w], [w, 0]] t) = rotation by w t.
  for (double angle : {0.1, 1.0, 3.0, 20.0}) {
    Eigen::Matrix2d a;
    a << 0.0, -angle, angle, 0.0;
    Eigen::Matrix2d r;
    r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
    EXPECT_LT((expm(a) - r).norm(), 1e-13 * std::max(1.0, angle));
  }
  // Nilpotent double integrator: exp([[0, dt], [0, 0]]) = [[1, dt], [0, 1]].
  Eigen::Matrix2d n;
  n << 0.0, 0.37, 0.0, 0.0;
  Eigen::Matrix2d en;
  en << 1.0, 0.37, 0.0, 1.0;
  EXPECT_LT((expm(n) - en).norm(), 1e-15);
  // Diagonal and zero; dynamic size.
  const Eigen::Vector3d d(-2.0, 0.5, 4.0);
  Eigen::MatrixXd dm = Eigen::MatrixXd(d.asDiagonal());
  const Eigen::MatrixXd ed = expm_dynamic(dm);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(ed(i, i), std::exp(d(i)), 1e-13 * std::exp(d(i)));
  EXPECT_EQ(expm(Eigen::Matrix3d::Zero().eval()), Eigen::Matrix3d::Identity());
  // exp(A) exp(-A) = I.
  std::mt19937_64 rng(2);
  NormalSampler normal;
  const Eigen::Matrix4d a = random_matrix<4>(rng, normal, 1.5);
  EXPECT_LT((expm(a) * expm(Eigen::Matrix4d(-a)) - Eigen::Matrix4d::Identity()).norm(), 1e-12);
}

TEST(VanLoan, DoubleIntegratorMatchesTheAnalyticQd) {
  // x = [p v], v_dot = w, E[w w] = q delta: Qd = q [dt^3/3, dt^2/2; dt^2/2, dt], A = [1 dt; 0 1].
  Eigen::Matrix2d F;
  F << 0.0, 1.0, 0.0, 0.0;
  const Eigen::Vector2d G(0.0, 1.0);
  const double q = 0.7;
  for (double dt : {1e-3, 0.01, 0.1, 1.0, 5.0}) {
    const auto d = van_loan<2, 1>(F, G, Eigen::Matrix<double, 1, 1>(q), dt);
    Eigen::Matrix2d qd;
    qd << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
    qd *= q;
    EXPECT_LT((d.Qd - qd).norm(), 1e-13 * qd.norm()) << dt;
    EXPECT_NEAR(d.A(0, 1), dt, 1e-14 * dt);
    // The thesis form: W = [dt^2/2, dt], Qd = W (q / dt) W^T.
    const auto t = thesis_discretisation<2, 1>(F, G, Eigen::Matrix<double, 1, 1>(q), dt);
    EXPECT_NEAR(t.W(0), dt * dt / 2.0, 1e-14 * dt);
    EXPECT_NEAR(t.W(1), dt, 1e-14 * dt);
    EXPECT_NEAR(t.Qd(0, 0), q * dt * dt * dt / 4.0, 1e-13 * q * dt * dt * dt);
  }
}

TEST(VanLoan, ApproachesTheFirstOrderFormForSmallSteps) {
  std::mt19937_64 rng(3);
  NormalSampler normal;
  const Eigen::Matrix<double, 4, 4> F = random_matrix<4>(rng, normal, 1.0);
  Eigen::Matrix<double, 4, 2> G;
  for (int i = 0; i < 8; ++i) G(i) = normal(rng);
  const Eigen::Matrix2d Qc = Eigen::Vector2d(0.3, 2.0).asDiagonal();
  const Eigen::Matrix<double, 4, 4> gqg = G * Qc * G.transpose();
  double previous = 0.0;
  for (double dt : {1e-2, 1e-3, 1e-4}) {
    const auto d = van_loan<4, 2>(F, G, Qc, dt);
    const double rel = (d.Qd - gqg * dt).norm() / (gqg * dt).norm();
    EXPECT_LT(rel, 5.0 * dt * F.norm());  // error O(dt) relative
    if (previous > 0.0) {
      EXPECT_NEAR(previous / rel, 10.0, 1.5);  // first order
    }
    previous = rel;
    // The thesis's Qd agrees with Van Loan to first order too.
    const auto t = thesis_discretisation<4, 2>(F, G, Qc, dt);
    EXPECT_LT((t.Qd - d.Qd).norm() / d.Qd.norm(), 5.0 * dt * F.norm());
    EXPECT_LT((t.A - d.A).norm(), 1e-12);
  }
}

TEST(CovarianceSeries, EqualsVanLoanAndUsesSparsity) {
  std::mt19937_64 rng(4);
  NormalSampler normal;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, 6, 6> F = random_matrix<6>(rng, normal, 1.0);
    // Zero ~60 % of F, like the filters' Jacobians.
    for (int i = 0; i < 36; ++i) {
      if (uniform01(rng) < 0.6) F(i) = 0.0;
    }
    Eigen::Matrix<double, 6, 6> G;
    for (int i = 0; i < 36; ++i) G(i) = normal(rng);
    const Eigen::Matrix<double, 6, 6> Qc = (Eigen::Matrix<double, 6, 1>() << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).finished().asDiagonal();
    Eigen::Matrix<double, 6, 6> P = random_matrix<6>(rng, normal, 1.0);
    P = P * P.transpose();
    const double dt = 0.01;
    const auto d = van_loan<6, 6>(F, G, Qc, dt);
    const Eigen::Matrix<double, 6, 6> expected = d.A * P * d.A.transpose() + d.Qd;
    Eigen::Matrix<double, 6, 6> Ps = P;
    const SeriesResult r =
        propagate_covariance_series<6>(Ps, F, G * Qc * G.transpose(), dt, 1e-14, 20);
    ASSERT_TRUE(r.converged);
    EXPECT_LT((Ps - expected).norm(), 1e-12 * expected.norm());
    EXPECT_EQ((Ps - Ps.transpose()).cwiseAbs().maxCoeff(), 0.0);
    // The thesis series equals its Pade form.
    ThesisDiscreteSystem<6, 6> ts;
    ASSERT_TRUE((thesis_discretisation_series<6, 6>(F, G, Qc.diagonal(), dt, 1e-15, 20, ts)));
    const auto tp = thesis_discretisation<6, 6>(F, G, Qc, dt);
    EXPECT_LT((ts.A - tp.A).norm(), 1e-13);
    EXPECT_LT((ts.Qd - tp.Qd).norm(), 1e-12 * tp.Qd.norm());
  }
  // Too few terms for a large step: reported, P untouched.
  Eigen::Matrix2d F;
  F << 0.0, 1.0, -100.0, 0.0;
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity();
  const SeriesResult r = propagate_covariance_series<2>(P, F, Eigen::Matrix2d::Zero(), 1.0, 1e-12, 5);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(P, Eigen::Matrix2d::Identity());
}

TEST(Symmetrise, MakesTheMatrixExactlySymmetric) {
  Eigen::Matrix3d p;
  p << 1, 2, 3, 2.5, 4, 5, 3, 5.5, 6;
  symmetrise(p);
  EXPECT_EQ(p, p.transpose());
  EXPECT_DOUBLE_EQ(p(0, 1), 2.25);
}

}  // namespace
}  // namespace quadnav::math
