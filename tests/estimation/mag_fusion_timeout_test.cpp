// The magnetometer's fusion timeout (estimation/supervisor.hpp, MagFusionTimeout) and the yaw
// reset it makes (FullFilter::reset_yaw for both engines, AhrsFilter::reset_yaw): the reset sets
// the yaw and its variance and decorrelates it from every other state; the streak counts only
// the gate's rejections; infinity (the thesis profile) never fires.

#include "quadnav/estimation/supervisor.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {
namespace {

constexpr std::uint64_t kSecond = 1'000'000;

// A dense, correlated covariance: every cross term non-zero.
template <int N>
Eigen::Matrix<double, N, N> correlated() {
  Eigen::Matrix<double, N, N> a = Eigen::Matrix<double, N, N>::Constant(0.01);
  a.diagonal().setConstant(0.1);
  return a;
}

// After reset_yaw(psi, sigma) at index i: x(i) = psi, P(i, i) = sigma^2, row and column i zero
// elsewhere, the rest of P unchanged.
template <class X, class P>
void expect_reset(const X& x, const P& before, const P& after, int i, double psi, double sigma) {
  EXPECT_DOUBLE_EQ(x(i), psi);
  EXPECT_DOUBLE_EQ(after(i, i), sigma * sigma);
  for (int j = 0; j < after.rows(); ++j) {
    if (j == i) continue;
    EXPECT_EQ(after(i, j), 0.0);
    EXPECT_EQ(after(j, i), 0.0);
    for (int k = 0; k < after.rows(); ++k) {
      if (k != i) {
        EXPECT_EQ(after(j, k), before(j, k));
      }
    }
  }
}

class FullYawReset : public ::testing::TestWithParam<FilterEngine> {};

TEST_P(FullYawReset, SetsTheYawAndItsVarianceAndDecorrelatesIt) {
  FullTuning t;
  t.engine = GetParam();
  FullFilter f({}, t);
  FullFilter::State x = FullFilter::State::Constant(0.05);
  x.segment<3>(kNavX) = Eigen::Vector3d(2.0, 2.0, -1.0);
  const FullFilter::Covariance P = correlated<NavModel::kStates>();
  f.initialise(0, x, P);
  f.reset_yaw(1.2, 0.03);
  expect_reset(f.state(), P, f.covariance(), kNavPsi, 1.2, 0.03);
  EXPECT_THROW(f.reset_yaw(std::nan(""), 0.03), std::invalid_argument);
  EXPECT_THROW(f.reset_yaw(0.0, 0.0), std::invalid_argument);
}

TEST_P(FullYawReset, ResetsToTheHeadingOfTheReadingAtTheCurrentTilt) {
  FullTuning t;
  t.engine = GetParam();
  FullFilter f({}, t);
  const Eigen::Vector3d truth(0.1, -0.05, math::deg_to_rad(30.0));
  FullFilter::State x = FullFilter::State::Zero();
  x.segment<3>(kNavPhi) = Eigen::Vector3d(truth(0), truth(1), math::deg_to_rad(-100.0));  // the heading 130 deg off
  f.initialise(0, x, correlated<NavModel::kStates>());
  // The body field of the true attitude: R^T m_ned, in some unit.
  const Eigen::Vector3d mag = 40.0 * math::dcm_from_euler(truth(0), truth(1), truth(2)).transpose() * f.mag_reference_ned();
  const HeadingReset h = f.reset_yaw_to_mag(mag);
  EXPECT_NEAR(f.state()(kNavPsi), truth(2), 1e-9);
  EXPECT_DOUBLE_EQ(h.psi_rad, f.state()(kNavPsi));
  EXPECT_DOUBLE_EQ(f.covariance()(kNavPsi, kNavPsi), h.sigma_rad * h.sigma_rad);
  // One reading's sigma: its horizontal-field noise plus the floor (the default field is level).
  EXPECT_NEAR(h.sigma_rad, std::sqrt(t.mag_var.maxCoeff()) + t.initial_sigma_min_yaw_rad, 1e-12);
  EXPECT_EQ(f.state()(kNavPhi), truth(0));  // roll and pitch kept
  EXPECT_EQ(f.state()(kNavTheta), truth(1));
}

INSTANTIATE_TEST_SUITE_P(Engines, FullYawReset, ::testing::Values(FilterEngine::kEkf, FilterEngine::kUkf),
                         [](const ::testing::TestParamInfo<FilterEngine>& i) {
                           return std::string(i.param == FilterEngine::kEkf ? "ekf" : "ukf");
                         });

TEST(AhrsYawReset, SetsTheYawAndItsVarianceAndDecorrelatesIt) {
  AhrsFilter f;
  const AhrsFilter::Covariance P = correlated<6>();
  f.initialise(0, AhrsFilter::State::Constant(0.05), P);
  f.reset_yaw(-2.0, 0.04);
  expect_reset(f.state(), P, f.covariance(), kAhrsPsi, -2.0, 0.04);
  const Eigen::Vector3d mag = math::dcm_from_euler(0.05, 0.05, 0.7).transpose() * f.setup().reference_ned();
  f.reset_yaw_to_mag(mag);
  EXPECT_NEAR(f.state()(kAhrsPsi), 0.7, 1e-9);
}

TEST(HeadingFromMag, StaysNextToTheCurrentYaw) {
  // A reading at 179 deg with the estimate at -179 deg: the reset moves 2 deg, not 358.
  const Eigen::Vector3d ref(1.0, 0.0, 0.0);
  const Eigen::Vector3d mag = math::dcm_from_euler(0.0, 0.0, math::deg_to_rad(179.0)).transpose() * ref;
  const HeadingReset h = heading_from_mag(mag, Eigen::Vector3d(0.0, 0.0, math::deg_to_rad(-179.0)), 0.0, ref, 0.0, 0.01);
  EXPECT_NEAR(math::rad_to_deg(h.psi_rad), -181.0, 1e-9);
  EXPECT_DOUBLE_EQ(h.sigma_rad, 0.01);
}

UpdateResult result(UpdateStatus s, double nis = 100.0) {
  UpdateResult u;
  u.status = s;
  u.nis = nis;
  return u;
}

TEST(MagFusionTimeout, FiresOnlyAfterTheGateHasRejectedEveryReadingForLongerThanTheTimeout) {
  MagFusionTimeout m(5.0);
  const UpdateResult rejected = result(UpdateStatus::kRejected);
  EXPECT_FALSE(m.due(0, rejected, true));
  EXPECT_FALSE(m.due(5 * kSecond, rejected, true));  // not longer than the timeout yet
  EXPECT_FALSE(m.due(4 * kSecond + kSecond / 2, result(UpdateStatus::kAccepted, 1.0), true));
  EXPECT_FALSE(m.due(9 * kSecond, rejected, true));  // an accepted reading restarted the streak
  // A reading a real-data check refused (no NIS) and an invalid one neither start nor end it.
  EXPECT_FALSE(m.due(10 * kSecond, result(UpdateStatus::kRejected, std::nan("")), true));
  EXPECT_FALSE(m.due(11 * kSecond, result(UpdateStatus::kInvalid, std::nan("")), true));
  // Not on an invalid tilt; the streak goes on and fires once the tilt is valid again.
  EXPECT_FALSE(m.due(14 * kSecond + 1, rejected, false));
  const auto due = m.due(14 * kSecond + 2, rejected, true);
  ASSERT_TRUE(due);
  EXPECT_NEAR(*due, 5.0, 1e-5);
  const RunEvent e = m.reset_made(14 * kSecond + 2, *due, {0.5, 0.03});
  EXPECT_EQ(e.what, "mag_fusion_timeout_reset");
  EXPECT_EQ(m.resets(), 1u);
  EXPECT_FALSE(m.due(15 * kSecond, rejected, true));  // the reset restarted the streak
}

TEST(MagFusionTimeout, TheThesisProfileNeverFires) {
  const FaultHandlingConfig thesis = profile_faults(Profile::kThesis);
  EXPECT_FALSE(std::isfinite(thesis.mag_fusion_timeout_s));
  MagFusionTimeout m(thesis.mag_fusion_timeout_s);
  for (std::uint64_t t = 0; t < 1000 * kSecond; t += kSecond) EXPECT_FALSE(m.due(t, result(UpdateStatus::kRejected), true));
  EXPECT_EQ(m.resets(), 0u);
  // The robust default outlasts the fault matrix's 3-s disturbances (tests/integration/fault_matrix_test.cpp).
  EXPECT_GT(profile_faults(Profile::kRobust).mag_fusion_timeout_s, 3.0);
}

}  // namespace
}  // namespace quadnav::estimation
