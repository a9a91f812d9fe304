#include "quadnav/control/mixer.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace quadnav::control {
namespace {

constexpr double kB = 3.13e-5;  // App. A-1
constexpr double kD = 7.5e-7;   // App. A-1

Eigen::Vector4d random_speeds(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> w(lo, hi);
  return {w(rng), w(rng), w(rng), w(rng)};
}

TEST(Mixer, ForwardMapIsCorrected337) {
  const Mixer mixer;
  const Eigen::Vector4d w(210.0, 190.0, 230.0, 250.0);
  const Eigen::Vector4d s = w.cwiseProduct(w);
  const Eigen::Vector4d T = kB * s;   // (3-35)
  const Eigen::Vector4d Q = kD * s;   // (3-36)
  const Eigen::Vector4d U = mixer.inputs_from_rotor_speeds(w);
  EXPECT_NEAR(U(kU1), T.sum(), 1e-12);
  EXPECT_NEAR(U(kU2), -T(1) + T(3), 1e-12);  // roll: l(-T2 + T4) of (3-19)
  EXPECT_NEAR(U(kU3), T(0) - T(2), 1e-12);   // pitch: l(T1 - T3) of (3-20)
  EXPECT_NEAR(U(kU4), -Q(0) + Q(1) - Q(2) + Q(3), 1e-14);  // (-1)^i sum M_Qi of (3-21)
  // The thesis's printed U2 = b(-O2^2 - O4^2) would be negative here; it is not.
  EXPECT_GT(U(kU2), 0.0);
}

TEST(Mixer, HoverGivesAppendixA1RotorSpeed) {
  const Mixer mixer;
  const MixerResult r = mixer.mix({0.53 * 9.806, 0.0, 0.0, 0.0});
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.rotor_speed_cmd_rad_s(i), 203.7425, 1e-3);  // Omega_H, App. A-1
    EXPECT_FALSE(r.saturated[i]);
  }
}

TEST(Mixer, RoundTripUnsaturated) {
  const Mixer mixer;
  std::mt19937_64 rng(1);
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector4d w = random_speeds(rng, 50.0, 590.0);
    const Eigen::Vector4d U = mixer.inputs_from_rotor_speeds(w);
    const MixerResult r = mixer.mix(U);
    EXPECT_LT((r.rotor_speed_cmd_rad_s - w).cwiseAbs().maxCoeff(), 1e-9);
    // U -> Omega -> U, absolute on every input (U4 is ~1e-2 N m, U1 ~10 N).
    EXPECT_LT((r.U_achieved - U).cwiseAbs().maxCoeff(), 1e-9);
    for (int i = 0; i < 4; ++i) {
      EXPECT_FALSE(r.saturated[i]);
      EXPECT_EQ(r.input_saturation[i], Saturation::kNone);
    }
  }
  // And the unconstrained inverse against the explicit squares.
  const Eigen::Vector4d w(300.0, 100.0, 420.0, 7.0);
  const Eigen::Vector4d s = mixer.rotor_speeds_squared_from_inputs(mixer.inputs_from_rotor_speeds(w));
  EXPECT_LT((s - w.cwiseProduct(w)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Mixer, EachInputMovesTheRightRotors) {
  const Mixer mixer;
  const Eigen::Vector4d hover(0.53 * 9.806, 0.0, 0.0, 0.0);
  const Eigen::Vector4d w0 = mixer.mix(hover).rotor_speed_cmd_rad_s;
  // +U2 (roll right): rotor 4 (left arm) faster, rotor 2 (right arm) slower.
  Eigen::Vector4d w = mixer.mix(hover + Eigen::Vector4d(0, 0.2, 0, 0)).rotor_speed_cmd_rad_s;
  EXPECT_GT(w(3), w0(3));
  EXPECT_LT(w(1), w0(1));
  EXPECT_NEAR(w(0), w0(0), 1e-9);
  // +U3 (nose up): rotor 1 (front) faster, rotor 3 (rear) slower.
  w = mixer.mix(hover + Eigen::Vector4d(0, 0, 0.2, 0)).rotor_speed_cmd_rad_s;
  EXPECT_GT(w(0), w0(0));
  EXPECT_LT(w(2), w0(2));
  EXPECT_NEAR(w(1), w0(1), 1e-9);
  // +U4: rotors 2 and 4 faster, 1 and 3 slower.
  w = mixer.mix(hover + Eigen::Vector4d(0, 0, 0, 0.005)).rotor_speed_cmd_rad_s;
  EXPECT_GT(w(1), w0(1));
  EXPECT_GT(w(3), w0(3));
  EXPECT_LT(w(0), w0(0));
  EXPECT_LT(w(2), w0(2));
}

TEST(Mixer, SaturatedRollPitchKeptThrustCutFirstThenYaw) {
  const Mixer mixer;
  const double s_max = 600.0 * 600.0;
  // Full thrust and a roll demand: roll is delivered exactly, thrust gives way.
  const Eigen::Vector4d U(mixer.max_thrust_N(), 1.0, 0.0, 0.0);
  MixerResult r = mixer.mix(U);
  EXPECT_NEAR(r.U_achieved(kU2), 1.0, 1e-9);
  EXPECT_NEAR(r.U_achieved(kU3), 0.0, 1e-9);
  EXPECT_NEAR(r.U_achieved(kU1), mixer.max_thrust_N() - 2.0 * 1.0, 1e-6);  // 4b * U2/(2b)
  EXPECT_EQ(r.input_saturation[kU1], Saturation::kUpper);
  EXPECT_EQ(r.input_saturation[kU2], Saturation::kNone);
  EXPECT_TRUE(r.saturated[3]);   // rotor 4 asked above Omega_max
  EXPECT_FALSE(r.saturated[1]);  // rotor 2 within range
  EXPECT_NEAR(r.rotor_speed_cmd_rad_s(3), 600.0, 1e-9);

  // Near full thrust with roll and yaw: roll and thrust exact, yaw cut to what is left.
  const double U1 = 0.9 * mixer.max_thrust_N();
  r = mixer.mix({U1, 0.5, 0.0, 0.1});
  EXPECT_NEAR(r.U_achieved(kU1), U1, 1e-9);
  EXPECT_NEAR(r.U_achieved(kU2), 0.5, 1e-9);
  EXPECT_GT(r.U_achieved(kU4), 0.0);  // same sign, less
  EXPECT_LT(r.U_achieved(kU4), 0.1);
  EXPECT_EQ(r.input_saturation[kU4], Saturation::kUpper);
  EXPECT_EQ(r.input_saturation[kU1], Saturation::kNone);
  // Yaw got the most that fits: some rotor sits at a limit.
  const double top = r.rotor_speed_cmd_rad_s.maxCoeff();
  EXPECT_NEAR(top * top, s_max, 1e-6);

  // Roll and pitch beyond the rotor range: both scaled by one factor, thrust centred.
  r = mixer.mix({0.53 * 9.806, 12.0, -6.0, 0.0});
  EXPECT_NEAR(r.U_achieved(kU2) / r.U_achieved(kU3), -2.0, 1e-9);
  EXPECT_LT(r.U_achieved(kU2), 12.0);
  EXPECT_EQ(r.input_saturation[kU2], Saturation::kUpper);
  EXPECT_EQ(r.input_saturation[kU3], Saturation::kLower);
  EXPECT_NEAR(r.rotor_speed_cmd_rad_s.maxCoeff(), 600.0, 1e-9);
  EXPECT_NEAR(r.rotor_speed_cmd_rad_s.minCoeff(), 0.0, 1e-9);

  // Zero thrust demand with a roll demand: the collective rises to deliver the roll.
  r = mixer.mix({0.0, -0.3, 0.0, 0.0});
  EXPECT_NEAR(r.U_achieved(kU2), -0.3, 1e-9);
  EXPECT_EQ(r.input_saturation[kU1], Saturation::kLower);
  EXPECT_NEAR(r.rotor_speed_cmd_rad_s(3), 0.0, 1e-9);
}

TEST(Mixer, CommandsAlwaysWithinLimits) {
  MixerParams p;
  p.rotor_speed_min_rad_s = 80.0;
  p.rotor_speed_max_rad_s = 450.0;
  const Mixer mixer(p);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u1(-5.0, 40.0), u23(-8.0, 8.0), u4(-0.5, 0.5);
  for (int k = 0; k < 10000; ++k) {
    const Eigen::Vector4d U(u1(rng), u23(rng), u23(rng), u4(rng));
    const MixerResult r = mixer.mix(U);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(r.rotor_speed_cmd_rad_s(i), 80.0);
      EXPECT_LE(r.rotor_speed_cmd_rad_s(i), 450.0);
    }
    // A cut input never changes sign, and never grows.
    for (int j = 1; j < 4; ++j) {
      EXPECT_GE(U(j) * r.U_achieved(j), -1e-12);
      EXPECT_LE(std::abs(r.U_achieved(j)), std::abs(U(j)) + 1e-9);
    }
  }
}

// True when the rotor-speed-squared vector built from collective c, roll/pitch part (P, R)
// and yaw part e fits the limits.
bool fits(double c, double P, double R, double e, double s_min, double s_max) {
  const Eigen::Vector4d s(c + P - e, c - R + e, c - P - e, c + R + e);
  return s.minCoeff() >= s_min && s.maxCoeff() <= s_max;
}

TEST(Mixer, SaturatedResultIsLexicographicallyBest) {
  // Brute-force oracle: thrust cannot get closer to the demand with the delivered roll/pitch
  // and any yaw between 0 and the demand; yaw cannot get closer at the delivered thrust;
  // roll/pitch are exact whenever they alone fit.
  const Mixer mixer;
  const double s_min = 0.0, s_max = 600.0 * 600.0, span = s_max - s_min;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u1(-2.0, 50.0), u23(-14.0, 14.0), u4(-0.4, 0.4);
  int cut_thrust = 0, cut_yaw = 0, cut_rp = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector4d U(u1(rng), u23(rng), u23(rng), u4(rng));
    const MixerResult r = mixer.mix(U);
    const double P = r.U_achieved(kU3) / (2.0 * kB), R = r.U_achieved(kU2) / (2.0 * kB);
    const double c = r.U_achieved(kU1) / (4.0 * kB), e = r.U_achieved(kU4) / (4.0 * kD);
    const double c0 = U(kU1) / (4.0 * kB), e0 = U(kU4) / (4.0 * kD);
    if (2.0 * std::max(std::abs(U(kU2)), std::abs(U(kU3))) / (2.0 * kB) <= span) {
      EXPECT_NEAR(r.U_achieved(kU2), U(kU2), 1e-9);
      EXPECT_NEAR(r.U_achieved(kU3), U(kU3), 1e-9);
    } else {
      ++cut_rp;
      EXPECT_NEAR(r.U_achieved(kU2) * U(kU3), r.U_achieved(kU3) * U(kU2), 1e-9);
    }
    const double step = 1e-6 * span;
    if (std::abs(c - c0) > 1e-6 * span) {
      ++cut_thrust;
      const double c_better = c + (c0 > c ? step : -step);
      for (int j = 0; j <= 200; ++j) {
        EXPECT_FALSE(fits(c_better, P, R, e0 * j / 200.0, s_min, s_max)) << U.transpose();
      }
    }
    if (std::abs(e - e0) > 1e-6 * span) {
      ++cut_yaw;
      EXPECT_FALSE(fits(c, P, R, e + (e0 > e ? step : -step), s_min, s_max)) << U.transpose();
    }
  }
  // The sample exercises every kind of cut.
  EXPECT_GT(cut_rp, 50);
  EXPECT_GT(cut_thrust, 50);
  EXPECT_GT(cut_yaw, 50);
}

TEST(Mixer, RejectsBadParameters) {
  EXPECT_THROW(Mixer({.thrust_factor_N_s2 = 0.0}), std::invalid_argument);
  EXPECT_THROW(Mixer({.drag_factor_N_m_s2 = -1e-7}), std::invalid_argument);
  EXPECT_THROW(Mixer({.rotor_speed_min_rad_s = -1.0}), std::invalid_argument);
  EXPECT_THROW(Mixer({.rotor_speed_min_rad_s = 600.0, .rotor_speed_max_rad_s = 600.0}),
               std::invalid_argument);
  const Mixer mixer;
  EXPECT_THROW((void)mixer.mix({std::nan(""), 0.0, 0.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::control
