// Every F = df/dx, G = df/dw and H = dh/dx of both models against central finite differences at
// >= 100 random states (scaled error < 1e-6).

#include <gtest/gtest.h>

#include <ostream>
#include <string>
#include <tuple>

#include "quadnav/estimation/ahrs_model.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/measurements/accel.hpp"
#include "quadnav/estimation/measurements/gyro_rest.hpp"
#include "quadnav/estimation/measurements/ir_range.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/measurements/mag_heading.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {

// gtest prints the form by name (found by ADL, so outside the unnamed namespace).
void PrintTo(IrModelForm form, std::ostream* os) { *os << (form == IrModelForm::kExact ? "exact" : "small_angle"); }

namespace {

using test::numerical_jacobian;
using test::scaled_error;

constexpr int kSamples = 200;
constexpr double kTol = 1e-6;

TEST(NavModelJacobians, FAndGMatchFiniteDifferences) {
  std::mt19937_64 rng(1);
  const math::Room room;
  const NavModel model(NavModel::NoiseVector::Ones(), 9.806);
  double worst_f = 0.0, worst_g = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const NavModel::StateVector x = test::random_nav_state(rng, room);
    const NavModel::InputVector u = test::random_nav_input(rng);
    NavModel::StateMatrix F;
    NavModel::NoiseMatrix G;
    model.jacobians(x, u, F, G);
    const NavModel::NoiseVector w0 = NavModel::NoiseVector::Zero();
    const auto Fn = numerical_jacobian<15, 15>(
        [&](const NavModel::StateVector& xx) { return model.derivative(xx, u, w0); }, x);
    const auto Gn = numerical_jacobian<15, 12>(
        [&](const NavModel::NoiseVector& ww) { return model.derivative(x, u, ww); }, w0);
    worst_f = std::max(worst_f, scaled_error(F, Fn));
    worst_g = std::max(worst_g, scaled_error(G, Gn));
  }
  EXPECT_LT(worst_f, kTol);
  EXPECT_LT(worst_g, kTol);
}

TEST(NavModelJacobians, FastPathEqualsDerivativeAndJacobians) {
  std::mt19937_64 rng(6);
  const NavModel model(NavModel::NoiseVector::Ones(), 9.806);
  for (int n = 0; n < kSamples; ++n) {
    const NavModel::StateVector x = test::random_nav_state(rng, math::Room{});
    const NavModel::InputVector u = test::random_nav_input(rng);
    NavModel::StateMatrix F, F2;
    NavModel::NoiseMatrix G, G2;
    NavModel::StateVector xd;
    model.jacobians(x, u, F, G);
    model.derivative_and_jacobians(x, u, xd, F2, G2);
    ASSERT_EQ(F, F2);
    ASSERT_EQ(G, G2);
    ASSERT_LT((xd - model.derivative(x, u, NavModel::NoiseVector::Zero())).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST(NavModelJacobians, InputJacobianIsMinusNoiseJacobianForTheImuColumns) {
  // The IMU noise enters exactly like a negative input perturbation (5-2, 5-5): df/du = -df/dw.
  std::mt19937_64 rng(2);
  const NavModel model(NavModel::NoiseVector::Ones(), 9.806);
  for (int n = 0; n < kSamples; ++n) {
    const NavModel::StateVector x = test::random_nav_state(rng, math::Room{});
    const NavModel::InputVector u = test::random_nav_input(rng);
    NavModel::StateMatrix F;
    NavModel::NoiseMatrix G;
    model.jacobians(x, u, F, G);
    const auto Bn = numerical_jacobian<15, 6>(
        [&](const NavModel::InputVector& uu) {
          return model.derivative(x, uu, NavModel::NoiseVector::Zero());
        },
        u);
    Eigen::Matrix<double, 15, 6> minus_g;
    minus_g << -G.middleCols<3>(kNavNoiseGyro), -G.middleCols<3>(kNavNoiseAcc);
    ASSERT_LT(scaled_error(minus_g, Bn), kTol);
  }
}

TEST(AhrsModelJacobians, FAndGMatchFiniteDifferences) {
  std::mt19937_64 rng(3);
  const AhrsModel model(AhrsModel::NoiseVector::Ones());
  double worst_f = 0.0, worst_g = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const AhrsModel::StateVector x = test::random_ahrs_state(rng);
    const AhrsModel::InputVector u(test::uniform(rng, -2, 2), test::uniform(rng, -2, 2),
                                   test::uniform(rng, -2, 2));
    AhrsModel::StateMatrix F;
    AhrsModel::NoiseMatrix G;
    model.jacobians(x, u, F, G);
    const AhrsModel::NoiseVector w0 = AhrsModel::NoiseVector::Zero();
    const auto Fn = numerical_jacobian<6, 6>(
        [&](const AhrsModel::StateVector& xx) { return model.derivative(xx, u, w0); }, x);
    const auto Gn = numerical_jacobian<6, 6>(
        [&](const AhrsModel::NoiseVector& ww) { return model.derivative(x, u, ww); }, w0);
    worst_f = std::max(worst_f, scaled_error(F, Fn));
    worst_g = std::max(worst_g, scaled_error(G, Gn));
  }
  EXPECT_LT(worst_f, kTol);
  EXPECT_LT(worst_g, kTol);
}

template <class Meas, int N>
double measurement_jacobian_error(const Meas& meas, const Eigen::Matrix<double, N, 1>& x) {
  constexpr int M = Meas::kDim;
  Eigen::Matrix<double, M, 1> h;
  Eigen::Matrix<double, M, N> H;
  EXPECT_TRUE(meas.evaluate(x, h, H));
  const auto Hn = numerical_jacobian<M, N>(
      [&](const Eigen::Matrix<double, N, 1>& xx) {
        Eigen::Matrix<double, M, 1> hh;
        Eigen::Matrix<double, M, N> HH;
        meas.evaluate(xx, hh, HH);
        return hh;
      },
      x);
  return scaled_error(H, Hn);
}

TEST(MeasurementJacobians, MagnetometerBothModels) {
  std::mt19937_64 rng(4);
  // An inclined field so that every component matters.
  const Eigen::Vector3d m = math::magnetic_reference_ned(math::Room{}, 1.0, 0.3);
  const MagMeasurement<15, kNavPhi> nav_mag(m, Eigen::Vector3d::Ones(), 0);
  const MagMeasurement<6, kAhrsPhi> ahrs_mag(m, Eigen::Vector3d::Ones(), 0);
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    worst = std::max(worst, measurement_jacobian_error(nav_mag, test::random_nav_state(rng, {})));
    worst = std::max(worst, measurement_jacobian_error(ahrs_mag, test::random_ahrs_state(rng)));
  }
  EXPECT_LT(worst, kTol);
}

TEST(MeasurementJacobians, StaticAccelerometer) {
  std::mt19937_64 rng(5);
  const StaticAccelMeasurement<6, kAhrsPhi> acc(9.806, Eigen::Vector3d::Ones(), 0);
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    worst = std::max(worst, measurement_jacobian_error(acc, test::random_ahrs_state(rng)));
  }
  EXPECT_LT(worst, kTol);
}

TEST(MeasurementJacobians, MagnetometerHeadingFullAndYawOnly) {
  // Any body field (here unrelated to the state, as a disturbed sample is), any state.
  std::mt19937_64 rng(7);
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const AhrsModel::StateVector x = test::random_ahrs_state(rng);
    const Eigen::Vector3d body(test::uniform(rng, -40, 40), test::uniform(rng, -40, 40), test::uniform(rng, -40, 40));
    const double z = test::uniform(rng, -3.0, 3.0);
    const MagHeadingMeasurement<6, kAhrsPhi> full(body, z, 1.0, 0, false);
    worst = std::max(worst, measurement_jacobian_error(full, x));
    // yaw_only: the same h, H with the roll/pitch columns zeroed.
    const MagHeadingMeasurement<6, kAhrsPhi> yaw(body, z, 1.0, 0, true);
    Eigen::Matrix<double, 1, 1> h_full, h_yaw;
    Eigen::Matrix<double, 1, 6> H_full, H_yaw;
    ASSERT_TRUE(full.evaluate(x, h_full, H_full));
    ASSERT_TRUE(yaw.evaluate(x, h_yaw, H_yaw));
    EXPECT_EQ(h_full(0), h_yaw(0));
    Eigen::Matrix<double, 1, 6> expect = H_full;
    expect(0, kAhrsPhi) = expect(0, kAhrsTheta) = 0.0;
    EXPECT_EQ(H_yaw, expect);
    EXPECT_EQ(H_yaw(0, kAhrsPsi), 1.0);
  }
  EXPECT_LT(worst, kTol);
}

TEST(MeasurementJacobians, GyroAtRest) {
  std::mt19937_64 rng(8);
  const GyroRestMeasurement<6, kAhrsBiasP> rest(Eigen::Vector3d::Ones(), 0);
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    worst = std::max(worst, measurement_jacobian_error(rest, test::random_ahrs_state(rng)));
  }
  EXPECT_LT(worst, kTol);
}

class IrJacobian : public ::testing::TestWithParam<std::tuple<int, IrModelForm>> {};

TEST_P(IrJacobian, MatchesFiniteDifferences) {
  const int sensor = std::get<0>(GetParam());
  const IrModelForm form = std::get<1>(GetParam());
  std::mt19937_64 rng(100 + static_cast<unsigned>(sensor));
  const FullSetup setup;
  using Ir = IrRangeMeasurement<15, kNavX, kNavPhi>;
  const Ir ir(setup.room, static_cast<math::IrSensor>(sensor),
              setup.ir_offsets_body_m[static_cast<std::size_t>(sensor)], form, 0.01, 0);
  double worst = 0.0;
  int tested = 0;
  int walls_seen = 0;
  std::array<bool, 6> seen{};
  while (tested < kSamples) {
    // (6-34) assumes a small yaw (5-4-2: |psi| < 40 deg); the exact model takes any yaw.
    const double max_psi = form == IrModelForm::kExact ? std::numbers::pi : 0.7;
    const NavModel::StateVector x = test::random_nav_state(rng, setup.room, 0.3, max_psi);
    // Skip the rare states where a difference step would cross a wall assignment.
    bool stable = true;
    for (int i = 0; i < 15 && stable; ++i) {
      NavModel::StateVector xp = x, xm = x;
      xp(i) += 1e-5;
      xm(i) -= 1e-5;
      stable = ir.assigned_wall(xp) == ir.assigned_wall(x) && ir.assigned_wall(xm) == ir.assigned_wall(x);
    }
    if (!stable) continue;
    seen[static_cast<std::size_t>(ir.assigned_wall(x))] = true;
    worst = std::max(worst, measurement_jacobian_error(ir, x));
    ++tested;
  }
  for (bool b : seen) walls_seen += b ? 1 : 0;
  EXPECT_LT(worst, kTol);
  if (form == IrModelForm::kExact) {
    // Random yaw over +-pi: the ray meets other walls too, and those Jacobians were tested.
    EXPECT_GE(walls_seen, 3);
  }
}

// Test names like X1_exact (not the raw bytes of the enum).
std::string ir_case_name(const ::testing::TestParamInfo<std::tuple<int, IrModelForm>>& info) {
  static const char* const kSensor[6] = {"X1", "X2", "Y1", "Y2", "Z1", "Z2"};
  return std::string(kSensor[std::get<0>(info.param)]) +
         (std::get<1>(info.param) == IrModelForm::kExact ? "_exact" : "_small_angle");
}

INSTANTIATE_TEST_SUITE_P(AllSensorsBothForms, IrJacobian,
                         ::testing::Combine(::testing::Range(0, 6),
                                            ::testing::Values(IrModelForm::kExact, IrModelForm::kSmallAngle)),
                         ir_case_name);

TEST(IrModel, ExactMatchesTheRoomGeometryOfTheSensorsModule) {
  // The filter's exact model and math::ir_range_to_wall (used by the simulator) agree, and the
  // small-angle form equals (5-10) in the level, aligned case.
  std::mt19937_64 rng(7);
  const FullSetup setup;
  for (int n = 0; n < kSamples; ++n) {
    const NavModel::StateVector x = test::random_nav_state(rng, setup.room, 0.3);
    const Eigen::Matrix3d R = math::dcm_from_euler(x(kNavPhi), x(kNavTheta), x(kNavPsi));
    for (int s = 0; s < 6; ++s) {
      const auto sensor = static_cast<math::IrSensor>(s);
      const Eigen::Vector3d offset = setup.ir_offsets_body_m[static_cast<std::size_t>(s)];
      const IrRangeMeasurement<15, kNavX, kNavPhi> ir(setup.room, sensor, offset,
                                                      IrModelForm::kExact, 0.01, 0);
      Eigen::Matrix<double, 1, 1> h;
      Eigen::Matrix<double, 1, 15> H;
      ASSERT_TRUE(ir.evaluate(x, h, H));
      const Eigen::Vector3d p = x.segment<3>(kNavX);
      const auto hit = math::first_hit(setup.room, Eigen::Vector3d(p + R * offset),
                                       Eigen::Vector3d(R * math::ir_axis_body(sensor)));
      EXPECT_NEAR(h(0), hit.distance_m, 1e-12);
      EXPECT_EQ(ir.assigned_wall(x), hit.wall);
      EXPECT_NEAR(h(0), math::ir_range_to_wall(setup.room, hit.wall, sensor, p, R, offset), 1e-12);
    }
  }
  // Level and aligned at p: the exact ranges are (5-9) minus the mounting offsets.
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.segment<3>(kNavX) << 1.0, 1.5, -0.7;
  const double expected[6] = {4.0 - 1.0 - 0.04, 1.0 - 0.04, 4.0 - 1.5 - 0.04,
                              1.5 - 0.04,       0.7 - 0.01, 4.0 - 0.7 - 0.01};
  const double expected_thesis[6] = {3.0, 1.0, 2.5, 1.5, 0.7, 3.3};
  for (int s = 0; s < 6; ++s) {
    const auto sensor = static_cast<math::IrSensor>(s);
    Eigen::Matrix<double, 1, 1> h = Eigen::Matrix<double, 1, 1>::Zero();
    Eigen::Matrix<double, 1, 15> H;
    ASSERT_TRUE((IrRangeMeasurement<15, kNavX, kNavPhi>(setup.room, sensor,
                                                       setup.ir_offsets_body_m[static_cast<std::size_t>(s)],
                                                       IrModelForm::kExact, 0.01, 0)
                    .evaluate(x, h, H)));
    EXPECT_NEAR(h(0), expected[s], 1e-12) << s;
    ASSERT_TRUE((IrRangeMeasurement<15, kNavX, kNavPhi>(setup.room, sensor, Eigen::Vector3d::Zero(),
                                                       IrModelForm::kSmallAngle, 0.01, 0)
                    .evaluate(x, h, H)));
    EXPECT_NEAR(h(0), expected_thesis[s], 1e-12) << s;
  }
}

TEST(IrModel, SmallAngleFormIsExactForXAndZButNotY) {
  // With zero offsets and a tilted, yawed vehicle: X and Z of (6-34) equal the exact model; Y
  // differs by the dropped sin(phi) sin(theta) sin(psi) term (docs/estimation.md).
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.segment<3>(kNavX) << 2.0, 2.0, -2.0;
  x(kNavPhi) = 0.2;
  x(kNavTheta) = 0.15;
  x(kNavPsi) = 0.3;
  const math::Room room;
  for (int s = 0; s < 6; ++s) {
    const auto sensor = static_cast<math::IrSensor>(s);
    Eigen::Matrix<double, 1, 1> he = Eigen::Matrix<double, 1, 1>::Zero(), hs = he;
    Eigen::Matrix<double, 1, 15> H;
    ASSERT_TRUE((IrRangeMeasurement<15, kNavX, kNavPhi>(room, sensor, Eigen::Vector3d::Zero(),
                                                       IrModelForm::kExact, 0.01, 0).evaluate(x, he, H)));
    ASSERT_TRUE((IrRangeMeasurement<15, kNavX, kNavPhi>(room, sensor, Eigen::Vector3d::Zero(),
                                                       IrModelForm::kSmallAngle, 0.01, 0).evaluate(x, hs, H)));
    if (s == 2 || s == 3) {
      const double exact_den = std::cos(0.2) * std::cos(0.3) + std::sin(0.2) * std::sin(0.15) * std::sin(0.3);
      EXPECT_NEAR(he(0), 2.0 / exact_den, 1e-12);
      EXPECT_GT(std::abs(he(0) - hs(0)), 1e-3);
    } else {
      EXPECT_NEAR(he(0), hs(0), 1e-12) << s;
    }
  }
}

}  // namespace
}  // namespace quadnav::estimation
