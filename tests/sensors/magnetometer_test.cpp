// Magnetometer model (5-6...5-8).

#include "quadnav/sensors/magnetometer.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using quadnav::math::dcm_from_euler;
using quadnav::math::deg_to_rad;
using quadnav::math::Room;
using quadnav::sensors::Generator;
using quadnav::sensors::make_generator;
using quadnav::sensors::MagConfig;
using quadnav::sensors::MagnetometerModel;

MagConfig noiseless(double inc_deg, double dec_deg) {
  MagConfig c;
  c.inclination_rad = deg_to_rad(inc_deg);
  c.declination_rad = deg_to_rad(dec_deg);
  c.noise_sigma.setZero();
  return c;
}

TEST(Magnetometer, LevelFacingRoomXMeasuresTheReferenceField) {
  const Room room{};  // psi_room = 0
  MagnetometerModel mag(noiseless(60.0, 2.0), room);
  Generator gen = make_generator(1, 2);
  const auto m = mag.sample(0, Matrix3d::Identity(), gen);
  ASSERT_TRUE(m);
  const Vector3d expected(std::cos(deg_to_rad(60.0)) * std::cos(deg_to_rad(2.0)),
                          std::cos(deg_to_rad(60.0)) * std::sin(deg_to_rad(2.0)),
                          std::sin(deg_to_rad(60.0)));
  EXPECT_LT((*m - expected).norm(), 1e-15);
  EXPECT_LT((mag.reference_ned() - expected).norm(), 1e-15);
}

TEST(Magnetometer, LevelFacingMagneticNorthSeesFieldInXZPlane) {
  // App. C test room heading and the Netherlands' field of figure 5-3.
  const Room room{4.05, 3.82, 2.56, deg_to_rad(87.0)};
  const double inc = 60.0, dec = 2.0;
  MagnetometerModel mag(noiseless(inc, dec), room);
  Generator gen = make_generator(1, 2);
  // Magnetic heading psi + psi_room - d = 0.
  const Matrix3d R = dcm_from_euler(0.0, 0.0, deg_to_rad(dec) - room.psi_room_rad);
  const auto m = mag.sample(0, R, gen);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->x(), std::cos(deg_to_rad(inc)), 1e-14);
  EXPECT_NEAR(m->y(), 0.0, 1e-14);
  EXPECT_NEAR(m->z(), std::sin(deg_to_rad(inc)), 1e-14);  // points down, +z
  // Turning right by 90 deg puts north on the left: -y in FRD.
  MagnetometerModel mag2(noiseless(inc, dec), room);
  const auto m2 = mag2.sample(0, dcm_from_euler(0.0, 0.0, deg_to_rad(dec) - room.psi_room_rad +
                                                             deg_to_rad(90.0)), gen);
  EXPECT_NEAR(m2->y(), -std::cos(deg_to_rad(inc)), 1e-14);
}

TEST(Magnetometer, TiltedAttitudeIsRTransposeTimesReference) {
  const Room room{4.0, 4.0, 4.0, 0.4};
  MagnetometerModel mag(noiseless(55.0, -3.0), room);
  Generator gen = make_generator(2, 2);
  for (int k = 0; k < 50; ++k) {
    const Matrix3d R = dcm_from_euler(0.02 * k - 0.5, 0.5 - 0.015 * k, 0.13 * k);
    const auto m = mag.sample(static_cast<std::uint64_t>(k) * 10'000, R, gen);
    ASSERT_TRUE(m);
    EXPECT_LT((*m - R.transpose() * mag.reference_ned()).norm(), 1e-14);
  }
}

TEST(Magnetometer, EverySampleIsNormalised) {
  MagConfig c;
  c.noise_sigma = Vector3d(0.2, 0.3, 0.1);  // large, so normalisation visibly matters
  MagnetometerModel mag(c, Room{});
  Generator gen = make_generator(3, 2);
  double max_raw_dev = 0.0;
  c.normalise = false;
  MagnetometerModel raw(c, Room{});
  Generator gen_raw = make_generator(3, 2);
  for (int k = 0; k < 2000; ++k) {
    const Matrix3d R = dcm_from_euler(0.001 * k, -0.0005 * k, 0.003 * k);
    const auto t = static_cast<std::uint64_t>(k) * 10'000;
    const auto m = mag.sample(t, R, gen);
    const auto r = raw.sample(t, R, gen_raw);
    ASSERT_TRUE(m && r);
    EXPECT_NEAR(m->norm(), 1.0, 1e-15);
    // Same stream: the normalised sample is the raw one scaled.
    EXPECT_LT((*m - r->normalized()).norm(), 1e-15);
    max_raw_dev = std::max(max_raw_dev, std::abs(r->norm() - 1.0));
  }
  EXPECT_GT(max_raw_dev, 0.1);
}

TEST(Magnetometer, RawNoiseStatistics) {
  MagConfig c;  // App. A-2 sigmas
  c.normalise = false;
  MagnetometerModel mag(c, Room{});
  Generator gen = make_generator(4, 2);
  const Matrix3d R = dcm_from_euler(0.1, 0.2, 0.3);
  const Vector3d truth = R.transpose() * mag.reference_ned();
  constexpr int kN = 100000;
  Vector3d s1 = Vector3d::Zero(), s2 = Vector3d::Zero();
  for (int k = 0; k < kN; ++k) {
    const Vector3d e = *mag.sample(static_cast<std::uint64_t>(k) * 10'000, R, gen) - truth;
    s1 += e;
    s2 += e.cwiseProduct(e);
  }
  for (int i = 0; i < 3; ++i) {
    const double sigma = c.noise_sigma(i);
    const double mean = s1(i) / kN;
    EXPECT_NEAR(mean, 0.0, 3.0 * sigma / std::sqrt(kN));
    EXPECT_NEAR(std::sqrt(s2(i) / kN - mean * mean), sigma, 3.0 * sigma / std::sqrt(2.0 * kN));
  }
}

}  // namespace
