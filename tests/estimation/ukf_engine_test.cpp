// The unscented engine alone (ukf.hpp): on a linear-Gaussian model it is the Kalman filter (the
// EKF engine to rounding), angles are averaged across the +-pi wrap, a measurement whose sigma
// points disagree on the data association is skipped and counted (and, when not skipped, every
// sigma point is evaluated against the association at the mean), gating and invalid samples are
// counted as the EKF's are. Its consistency on the 15-state flight: filters_test (FullFilter)
// and tests/integration (50-run default flight).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "linear_models.hpp"
#include "quadnav/estimation/ekf.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/ukf.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/statistics.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

using test::ConstantVelocityModel;
using test::PositionMeasurement;
using test::SpeedMeasurement;

TEST(UkfEngine, OnALinearModelItIsTheKalmanFilter) {
  // F is nilpotent, so the Euler step is e^{F dt} exactly and the unscented transform of a linear
  // map is exact: the UKF must equal the EKF engine to rounding, step after step.
  std::mt19937_64 rng(7);
  math::NormalSampler normal;
  const Eigen::Matrix4d P0 = Eigen::Vector4d(1.0, 0.5, 2.0, 0.3).asDiagonal();
  Ekf<ConstantVelocityModel, 2> ekf{ConstantVelocityModel(0.5)};
  Ukf<ConstantVelocityModel, 2> ukf{ConstantVelocityModel(0.5)};
  const Eigen::Vector4d x0(0.3, -0.2, 1.0, 0.5);
  ekf.reset(x0, P0);
  ukf.reset(x0, P0);
  const ConstantVelocityModel::InputVector u = ConstantVelocityModel::InputVector::Zero();
  for (int k = 0; k < 200; ++k) {
    ekf.predict(u, 0.02);
    ukf.predict(u, 0.02);
    const Eigen::Vector2d z(0.3 + 0.01 * k + 0.2 * normal(rng), 1.0 + 0.2 * normal(rng));
    const UpdateResult re = ekf.update(PositionMeasurement{}, z);
    const UpdateResult ru = ukf.update(PositionMeasurement{}, z);
    ASSERT_EQ(ru.status, UpdateStatus::kAccepted);
    EXPECT_NEAR(ru.nis, re.nis, 1e-9 * (1.0 + re.nis)) << "step " << k;
    if (k % 3 == 0) {
      const Eigen::Matrix<double, 1, 1> zs(0.1 * normal(rng));
      EXPECT_NEAR(ukf.update(SpeedMeasurement{}, zs).nis, ekf.update(SpeedMeasurement{}, zs).nis, 1e-9);
    }
    ASSERT_LT((ukf.state() - ekf.state()).norm(), 1e-10) << "step " << k;
    ASSERT_LT((ukf.covariance() - ekf.covariance()).norm(), 1e-10 * ekf.covariance().norm()) << "step " << k;
  }
  EXPECT_EQ(ukf.stats(0).accepted, 200u);
  EXPECT_EQ(ukf.stats(1).accepted, ekf.stats(1).accepted);
  EXPECT_EQ(ukf.root_fallbacks(), 0u);
}

// One wrapped angle at rest: x_dot = 0, noise on the rate.
class AngleModel : public ModelTraits<1, 1, 1> {
 public:
  StateVector derivative(const StateVector&, const InputVector& u, const NoiseVector& w) const {
    return StateVector(u(0) + w(0));
  }
  void jacobians(const StateVector&, const InputVector&, StateMatrix& F, NoiseMatrix& G) const {
    F.setZero();
    G.setOnes();
  }
  NoiseVector noise_psd() const { return NoiseVector(1e-4); }
  void normalise(StateVector& x) const { x(0) = math::wrap_pi(x(0)); }
};

TEST(UkfEngine, AnglesAreAveragedAcrossTheWrap) {
  // Mean just below pi with sigma 0.3: half the sigma points wrap to about -pi. A raw average
  // would put the mean near 0; the differences from the central point keep it at the angle.
  Ukf<AngleModel, 1> ukf;
  const double x0 = std::numbers::pi - 0.05;
  ukf.reset(AngleModel::StateVector(x0), AngleModel::StateMatrix(0.09));
  ukf.predict(AngleModel::InputVector(0.5), 0.2);  // +0.1 rad: across the wrap
  EXPECT_NEAR(ukf.state()(0), x0 + 0.1 - 2.0 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(ukf.covariance()(0, 0), 0.09 + 1e-4 * 0.2, 1e-12);
}

// A scalar measurement of x(0)'s distance to the nearer of two "walls" at -1 and +1: its
// association is the wall (0: x >= 0 side, +1; 1: the -1 wall), held by with_association.
struct TwoWallMeasurement {
  static constexpr int kDim = 1;
  int held{-1};
  int association(const Eigen::Vector4d& x) const { return x(0) >= 0.0 ? 0 : 1; }
  TwoWallMeasurement with_association(int a) const { return TwoWallMeasurement{a}; }
  bool evaluate(const Eigen::Vector4d& x, Eigen::Matrix<double, 1, 1>& h, Eigen::Matrix<double, 1, 4>& H) const {
    const int a = held >= 0 ? held : association(x);
    h(0) = a == 0 ? 1.0 - x(0) : x(0) + 1.0;
    H.setZero();
    H(0, 0) = a == 0 ? -1.0 : 1.0;
    return true;
  }
  Eigen::Matrix<double, 1, 1> noise_variance() const { return Eigen::Matrix<double, 1, 1>(0.01); }
  int kind() const { return 0; }
};
static_assert(AssociatedMeasurement<TwoWallMeasurement, 4>);
static_assert(!AssociatedMeasurement<PositionMeasurement, 4>);

TEST(UkfEngine, AmbiguousAssociationIsSkippedAndCountedOrHeldAtTheMean) {
  const Eigen::Vector4d x(0.2, 0.0, 0.0, 0.0);
  const Eigen::Matrix4d wide = Eigen::Vector4d(0.25, 0.1, 0.1, 0.1).asDiagonal();    // sigma points cross 0
  const Eigen::Matrix4d narrow = Eigen::Vector4d(0.001, 0.1, 0.1, 0.1).asDiagonal();  // they do not
  const Eigen::Matrix<double, 1, 1> z(0.75);
  Ukf<ConstantVelocityModel, 2> skip;
  skip.reset(x, wide);
  const UpdateResult r = skip.update(TwoWallMeasurement{}, z);
  EXPECT_EQ(r.status, UpdateStatus::kAmbiguous);
  EXPECT_TRUE(std::isnan(r.nis));
  EXPECT_EQ(skip.stats(0).ambiguous, 1u);
  EXPECT_EQ(skip.stats(0).accepted, 0u);
  EXPECT_EQ(skip.state(), x);  // nothing changed
  EXPECT_EQ(skip.covariance(), wide);
  skip.reset(x, narrow);
  EXPECT_EQ(skip.update(TwoWallMeasurement{}, z).status, UpdateStatus::kAccepted);

  // Not skipped: every sigma point is evaluated against the mean's wall, so the update is the
  // linear one of h = 1 - x(0) (the Kalman filter), not the kinked mixture of both walls.
  UkfOptions keep;
  keep.skip_ambiguous_association = false;
  Ukf<ConstantVelocityModel, 2> held(ConstantVelocityModel(), EkfOptions(), keep);
  held.reset(x, wide);
  EXPECT_EQ(held.update(TwoWallMeasurement{}, z).status, UpdateStatus::kAccepted);
  const double k = -0.25 / (0.25 + 0.01);  // P H^T / S with H = -1
  EXPECT_NEAR(held.state()(0), 0.2 + k * (0.75 - 0.8), 1e-12);
  EXPECT_NEAR(held.covariance()(0, 0), 0.25 - 0.25 * 0.25 / 0.26, 1e-12);
  EXPECT_EQ(held.stats(0).ambiguous, 0u);
}

TEST(UkfEngine, GateAndInvalidSamplesAreCountedAsTheEkfCountsThem) {
  Ukf<ConstantVelocityModel, 2> ukf;
  ukf.reset(Eigen::Vector4d::Zero(), Eigen::Matrix4d::Identity() * 0.01);
  ukf.set_gate(0, GateConfig{true, 0.999});
  const Eigen::Vector4d x_before = ukf.state();
  // 10 sigma of S = 0.01 + 0.04 per axis.
  const UpdateResult r = ukf.update(PositionMeasurement{}, Eigen::Vector2d(10.0 * std::sqrt(0.05), 0.0));
  EXPECT_EQ(r.status, UpdateStatus::kRejected);
  EXPECT_NEAR(r.nis, 100.0, 1e-9);
  EXPECT_EQ(ukf.stats(0).rejected, 1u);
  EXPECT_EQ(ukf.state(), x_before);
  EXPECT_EQ(ukf.update(PositionMeasurement{}, Eigen::Vector2d(std::nan(""), 0.0)).status, UpdateStatus::kInvalid);
  EXPECT_EQ(ukf.stats(0).invalid, 1u);
  EXPECT_EQ(ukf.update(PositionMeasurement{}, Eigen::Vector2d(0.1, -0.1)).status, UpdateStatus::kAccepted);
  EXPECT_THROW(ukf.predict(ConstantVelocityModel::InputVector::Zero(), 0.0), std::invalid_argument);
  EXPECT_THROW((Ukf<ConstantVelocityModel, 2>(ConstantVelocityModel(), EkfOptions(), UkfOptions{0.0, 2.0, 0.0, true})),
               std::invalid_argument);
}

TEST(UkfEngine, IrRangeHeldToAWallMeasuresThatWallsPlane) {
  // X1 looking along +x from near the far-x/floor edge, pitched down: the ray meets the floor
  // first. Held to the far wall it gives the distance to the plane x = 4 instead.
  const FullSetup setup;
  const FullFilter f(setup, FullTuning{});
  const auto meas = f.ir_measurement(0);
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x(kNavX) = 3.0;
  x(kNavY) = 2.0;
  x(kNavZ) = -0.1;
  x(kNavTheta) = -0.3;  // nose down in NED (positive theta is nose up)
  const math::Wall first = static_cast<math::Wall>(meas.association(x));
  Eigen::Matrix<double, 1, 1> h_first, h_held;
  Eigen::Matrix<double, 1, 15> H;
  ASSERT_TRUE(meas.evaluate(x, h_first, H));
  ASSERT_TRUE(meas.with_association(static_cast<int>(math::Wall::kXFar)).evaluate(x, h_held, H));
  EXPECT_EQ(first, math::Wall::kFloor);
  // Floor 0.1 m below at sin 0.3 of the ray: ~0.34 m; the far wall 1 m ahead at cos 0.3: ~1.05 m.
  EXPECT_NEAR(h_first(0), 0.34, 0.05);
  EXPECT_NEAR(h_held(0), 1.05, 0.05);
  // Held to the wall it meets first anyway: the same as the unheld model, bit for bit.
  ASSERT_TRUE(meas.with_association(static_cast<int>(first)).evaluate(x, h_held, H));
  EXPECT_EQ(h_held(0), h_first(0));
  EXPECT_THROW((void)meas.with_association(6), std::out_of_range);
}

}  // namespace
}  // namespace quadnav::estimation
