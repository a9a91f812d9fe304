// Observability (6-2-1, 6-2-4, App. F and H): AHRS rank 6; full filter rank 15 with the sensor
// sets of H-1..H-5 and rank 14 (condition ~1e17) with X1-Y1-Z1 at generic states; rank 14 at an
// exactly level hover with zero biases even with six sensors; the rule of the 63-subset table.

#include <gtest/gtest.h>

#include <random>

#include "quadnav/estimation/observability.hpp"
#include "quadnav/math/rotation.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

// A generic state where every sensor sees its own wall (moderate tilt and yaw, away from walls).
NavModel::StateVector generic_state(std::mt19937_64& rng, const FullSetup& setup) {
  for (;;) {
    const NavModel::StateVector x = test::random_nav_state(rng, setup.room, 0.8, 0.5, 0.3);
    bool own = true;
    for (int s = 0; s < 6; ++s) {
      const FullFilter f(setup);
      own = own && f.ir_measurement(s).assigned_wall(x) == ir_own_wall(static_cast<math::IrSensor>(s));
    }
    if (own) return x;
  }
}

// The rule the 63-row table shows: full rank iff every axis has a sensor on it and at least one
// axis has both of its sensors (an opposing pair).
bool rule_predicts_full_rank(IrMask m) {
  bool every_axis = true, some_pair = false;
  for (int axis = 0; axis < 3; ++axis) {
    const bool a = (m >> (2 * axis)) & 1u, b = (m >> (2 * axis + 1)) & 1u;
    every_axis = every_axis && (a || b);
    some_pair = some_pair || (a && b);
  }
  return every_axis && some_pair;
}

TEST(Observability, AhrsHasFullRankSixAtGenericStates) {
  std::mt19937_64 rng(51);
  const AhrsSetup setup;
  for (int n = 0; n < 100; ++n) {
    const AhrsModel::StateVector x = test::random_ahrs_state(rng);
    const Eigen::Vector3d w(test::uniform(rng, -1, 1), test::uniform(rng, -1, 1),
                            test::uniform(rng, -1, 1));
    const ObservabilityReport r = ahrs_observability(setup, x, w);
    EXPECT_EQ(r.rank, 6);
    EXPECT_TRUE(r.observable());
    EXPECT_LT(r.condition, 1e6);
  }
}

TEST(Observability, FullFilterRanksOfAppendixH) {
  std::mt19937_64 rng(52);
  const FullSetup setup;
  const char* full_sets[] = {"X1,X2,Y1,Y2,Z1,Z2",  // H-1
                             "X1,X2,Y1,Y2,Z1",     // H-2
                             "X1,X2,Y1,Z1",        // H-3
                             "X1,Y1,Y2,Z1",        // H-4
                             "X1,Y1,Z1,Z2"};       // H-5
  for (int n = 0; n < 100; ++n) {
    const NavModel::StateVector x = generic_state(rng, setup);
    const NavModel::InputVector u = test::random_nav_input(rng);
    for (const char* set : full_sets) {
      const ObservabilityReport r = full_observability(setup, x, u, parse_ir_mask(set));
      EXPECT_EQ(r.rank, 15) << set;
      EXPECT_LT(r.condition, 1e8) << set;
    }
    const ObservabilityReport h6 = full_observability(setup, x, u, parse_ir_mask("X1,Y1,Z1"));
    EXPECT_EQ(h6.rank, 14);  // H-6
    EXPECT_GT(h6.condition, 1e14);
    // Both IR forms agree on the rank.
    EXPECT_EQ(full_observability(setup, x, u, kAllIr, IrModelForm::kSmallAngle).rank, 15);
    EXPECT_EQ(
        full_observability(setup, x, u, parse_ir_mask("X1,Y1,Z1"), IrModelForm::kSmallAngle).rank,
        14);
  }
}

TEST(Observability, LevelHoverWithZeroBiasesIsRankFourteenEvenWithSixSensors) {
  const FullSetup setup;
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.head<3>() << 2.0, 2.0, -1.5;
  NavModel::InputVector u;
  u << 0, 0, 0, 0, 0, -9.806;
  const ObservabilityReport r = full_observability(setup, x, u, kAllIr);
  EXPECT_EQ(r.rank, 14);
  // The lost direction: horizontal accelerometer bias against the tilt about the field m_ned
  // (here horizontal, A-2): only these five entries are non-zero.
  const Eigen::VectorXd v = r.weakest_direction;
  const double in_bias_and_tilt = v.segment<2>(kNavBiasAx).squaredNorm() + v.segment<2>(kNavPhi).squaredNorm();
  EXPECT_NEAR(in_bias_and_tilt, 1.0, 1e-9);
  const Eigen::Vector3d m = setup.reference_ned();
  // The bias part is horizontal and perpendicular to the field's horizontal direction.
  EXPECT_NEAR(v(kNavBiasAx) * m.x() + v(kNavBiasAy) * m.y(), 0.0, 1e-9);
  // Named by state: the direction lies mostly in the horizontal accelerometer biases (the tilt's
  // part is 1/g of it, split between phi and theta: each under kUnobservableShare).
  ASSERT_EQ(r.unobservable_basis.cols(), 1);
  EXPECT_EQ(unobservable_states(r), (std::vector<int>{kNavBiasAx, kNavBiasAy}));
  EXPECT_NEAR(unobservable_shares(r).squaredNorm(), 1.0, 1e-9) << "one null direction: the shares' squares sum to 1";
  // Six sensors at a generic state: observable, nothing named.
  std::mt19937_64 rng(7);
  const ObservabilityReport g = full_observability(setup, generic_state(rng, setup), test::random_nav_input(rng), kAllIr);
  ASSERT_EQ(g.rank, 15);
  EXPECT_TRUE(unobservable_states(g).empty());
  EXPECT_EQ(unobservable_shares(g).size(), 15);
}

TEST(Observability, TableOfAll63SubsetsFollowsTheRule) {
  std::mt19937_64 rng(53);
  for (double inclination_deg : {0.0, 60.0}) {
    FullSetup setup;
    setup.mag_inclination_rad = math::deg_to_rad(inclination_deg);
    for (int n = 0; n < 10; ++n) {
      const NavModel::StateVector x = generic_state(rng, setup);
      const NavModel::InputVector u = test::random_nav_input(rng);
      const std::vector<IrSubsetRow> table = ir_subset_table(setup, x, u);
      ASSERT_EQ(table.size(), 63u);
      int full = 0;
      for (const IrSubsetRow& row : table) {
        const bool predicted = rule_predicts_full_rank(row.mask);
        EXPECT_EQ(row.report.observable(), predicted) << row.name << " at inclination "
                                                      << inclination_deg;
        full += row.report.observable() ? 1 : 0;
        // No axis covered at all: that coordinate is a free integrator; deficiency >= 1.
        EXPECT_LE(row.report.rank, 15);
      }
      EXPECT_EQ(full, 19);  // 3^3 subsets cover every axis, minus the 2^3 without a pair
    }
  }
}

TEST(Observability, AlongATrajectoryAndHelpers) {
  std::mt19937_64 rng(54);
  const FullSetup setup;
  std::vector<NavModel::StateVector> xs;
  std::vector<NavModel::InputVector> us;
  for (int n = 0; n < 20; ++n) {
    xs.push_back(generic_state(rng, setup));
    us.push_back(test::random_nav_input(rng));
  }
  const auto along = full_observability_along(setup, xs, us, parse_ir_mask("X1-X2-Y1-Y2-Z1"));
  ASSERT_EQ(along.size(), 20u);
  for (const auto& r : along) EXPECT_EQ(r.rank, 15);
  us.pop_back();
  EXPECT_THROW(full_observability_along(setup, xs, us, kAllIr), std::invalid_argument);
  EXPECT_EQ(ir_mask_name(parse_ir_mask("x1, y2,Z2")), "X1-Y2-Z2");
  EXPECT_EQ(ir_mask_name(0), "none");
  EXPECT_THROW(parse_ir_mask("X1,X3"), std::invalid_argument);
  // W has the structure of (6-19).
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(2, 2);
  F(0, 1) = 1.0;
  Eigen::MatrixXd H(1, 2);
  H << 1.0, 0.0;
  const Eigen::MatrixXd W = observability_matrix(F, H);
  EXPECT_EQ(W, Eigen::Matrix2d::Identity());
  Eigen::MatrixXd Hv(1, 2);
  Hv << 0.0, 1.0;  // velocity only: position unobservable
  const ObservabilityReport r = analyse_observability(F, Hv);
  EXPECT_EQ(r.rank, 1);
  EXPECT_NEAR(std::abs(r.weakest_direction(0)), 1.0, 1e-12);
  EXPECT_EQ(unobservable_states(r), std::vector<int>{0}) << "the position, named by its index";
  EXPECT_NEAR(unobservable_shares(r)(0), 1.0, 1e-12);
}

}  // namespace
}  // namespace quadnav::estimation
