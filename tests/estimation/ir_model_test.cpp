// The IR range model's geometry (6-34d..i): the exact form against math/room.hpp (the
// simulator's), the small-angle form against (5-10). Its Jacobians are checked, with every other
// model's, by tests/estimation/jacobian_suite_test.cpp.

#include <gtest/gtest.h>

#include <cmath>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/measurements/ir_range.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

constexpr int kSamples = 200;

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
