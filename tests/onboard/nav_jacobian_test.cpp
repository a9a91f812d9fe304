// The onboard navigation filter's formulas (nav_filter.hpp) against double-precision references
// at random states: the period transition Phi against numerical differentiation of the nominal
// propagation, the covariance maps against Phi P Phi^T, the process noise against Van Loan's
// integral, the magnetometer and IR rows (h and H) against their exact models and numerical
// differentiation, and the integer and conversion helpers against their arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/onboard/flight_slot.hpp"
#include "quadnav/onboard/nav_accumulator.hpp"
#include "quadnav/onboard/nav_filter.hpp"

#include "nav_reference.hpp"

namespace quadnav::onboard {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat15 = Eigen::Matrix<double, 15, 15>;
using Vec15 = Eigen::Matrix<double, 15, 1>;

constexpr int kDraws = 200;

// 15 x 15 products by plain loops: Eigen's fixed-size product templates would be instantiated
// for every expression here and make this file slow to compile.
Mat15 mul(const Mat15& a, const Mat15& b) {
  Mat15 c;
  for (int i = 0; i < 15; ++i) {
    for (int j = 0; j < 15; ++j) {
      double s = 0.0;
      for (int k = 0; k < 15; ++k) s += a(i, k) * b(k, j);
      c(i, j) = s;
    }
  }
  return c;
}
Mat15 mul_t(const Mat15& a, const Mat15& b) { return mul(a, Mat15(b.transpose())); }  // a b^T
Vec15 mul(const Mat15& a, const Vec15& x) {
  Vec15 y;
  for (int i = 0; i < 15; ++i) {
    double s = 0.0;
    for (int k = 0; k < 15; ++k) s += a(i, k) * x(k);
    y(i) = s;
  }
  return y;
}
Mat15 outer(const Vec15& a, const Vec15& b) {
  Mat15 c;
  for (int i = 0; i < 15; ++i) {
    for (int j = 0; j < 15; ++j) c(i, j) = a(i) * b(j);
  }
  return c;
}

// Largest |entry| of a matrix or of a difference (one instantiation each).
double max_abs(const Mat15& a) {
  double m = 0.0;
  for (int i = 0; i < 15; ++i) {
    for (int j = 0; j < 15; ++j) m = std::max(m, std::abs(a(i, j)));
  }
  return m;
}
double max_abs(const Vec15& a) {
  double m = 0.0;
  for (int i = 0; i < 15; ++i) m = std::max(m, std::abs(a(i)));
  return m;
}

// float to double, explicitly (clang's -Wdouble-promotion refuses the implicit promotion).
constexpr double dbl(float v) { return static_cast<double>(v); }

// The nominal state in double.
struct Nominal {
  Vec3 p, v, ba;
  Eigen::Quaterniond q;
  Vec3 bg;
};

Eigen::Quaterniond exp_q(const Vec3& v) {
  const double n = v.norm();
  if (n < 1e-300) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(n, v / n));
}
Vec3 log_q(const Eigen::Quaterniond& q) {
  Eigen::AngleAxisd aa(q.w() < 0 ? Eigen::Quaterniond(-q.coeffs()) : q);
  return aa.angle() * aa.axis();
}

// x (+) dx: p + dp, v + dv, ba + dba, Exp(dtheta) q, bg + dbg.
Nominal inject(const Nominal& x, const Vec15& d) {
  Nominal y = x;
  y.p += d.segment<3>(kNavDp);
  y.v += d.segment<3>(kNavDv);
  y.ba += d.segment<3>(kNavDba);
  y.q = (exp_q(d.segment<3>(kNavDtheta)) * x.q).normalized();
  y.bg += d.segment<3>(kNavDbg);
  return y;
}
Vec15 difference(const Nominal& a, const Nominal& b) {  // a (-) b
  Vec15 d;
  d.segment<3>(kNavDp) = a.p - b.p;
  d.segment<3>(kNavDv) = a.v - b.v;
  d.segment<3>(kNavDba) = a.ba - b.ba;
  d.segment<3>(kNavDtheta) = log_q(a.q * b.q.conjugate());
  d.segment<3>(kNavDbg) = a.bg - b.bg;
  return d;
}

// The discrete nominal propagation of nav_predict_nominal in double (exact Exp).
Nominal predict_ref(Nominal x, const Vec3& dtheta, const Vec3& dvel, double T, double g) {
  const Vec3 half = 0.5 * (dtheta - x.bg * T);
  const Vec3 dvb = dvel - x.ba * T;
  const Eigen::Quaterniond qmid = x.q * exp_q(half);
  const Vec3 dv = qmid.toRotationMatrix() * dvb + Vec3(0, 0, g * T);
  x.p += (x.v + 0.5 * dv) * T;
  x.v += dv;
  x.q = (qmid * exp_q(half)).normalized();
  return x;
}

NavNominal to_float(const Nominal& x) { return test::to_float_nominal(x.p, x.v, x.ba, x.q, x.bg); }
Nominal to_double(const NavNominal& f) {
  Nominal x;
  x.p = Vec3(dbl(f.p[0]), dbl(f.p[1]), dbl(f.p[2]));
  x.v = Vec3(dbl(f.v[0]), dbl(f.v[1]), dbl(f.v[2]));
  x.ba = Vec3(dbl(f.ba[0]), dbl(f.ba[1]), dbl(f.ba[2]));
  x.bg = Vec3(dbl(f.bg[0]), dbl(f.bg[1]), dbl(f.bg[2]));
  x.q = Eigen::Quaterniond(dbl(f.q[0]), dbl(f.q[1]), dbl(f.q[2]), dbl(f.q[3]));
  return x;
}

struct Draw {
  Nominal x;
  Vec3 dtheta, dvel;
  double T;
};

Draw random_draw(std::mt19937_64& rng, const NavParams& prm) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Draw d;
  d.x.p = Vec3(0.3 + 3.4 * 0.5 * (u(rng) + 1), 0.3 + 3.4 * 0.5 * (u(rng) + 1), -0.3 - 3.4 * 0.5 * (u(rng) + 1));
  d.x.v = 1.5 * Vec3(u(rng), u(rng), u(rng));
  d.x.ba = 0.3 * Vec3(u(rng), u(rng), u(rng));
  d.x.bg = 0.05 * Vec3(u(rng), u(rng), u(rng));
  d.x.q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
  d.T = 0.02 + 0.08 * 0.5 * (u(rng) + 1);  // 12..50 Hz
  const Vec3 rate = 2.0 * Vec3(u(rng), u(rng), u(rng));                           // rad/s
  const Vec3 f = d.x.q.conjugate() * Vec3(0, 0, -dbl(prm.gravity_m_s2)) + 3.0 * Vec3(u(rng), u(rng), u(rng));
  d.dtheta = rate * d.T;
  d.dvel = f * d.T;
  return d;
}

NavImu imu_of(const Draw& d) {
  NavImu imu;
  for (int i = 0; i < 3; ++i) {
    imu.dtheta_rad[i] = static_cast<float>(d.dtheta(i));
    imu.dvel_m_s[i] = static_cast<float>(d.dvel(i));
  }
  imu.dt_s = static_cast<float>(d.T);
  return imu;
}

// Phi of the onboard block maps, column by column.
Mat15 onboard_phi(const NavPredictTerms& t) {
  Mat15 Phi;
  for (int j = 0; j < 15; ++j) {
    float e[kNavStates] = {};
    e[j] = 1.0f;
    nav_transition_apply(t, e);
    for (int i = 0; i < 15; ++i) Phi(i, j) = dbl(e[i]);
  }
  return Phi;
}

Mat15 unpack(const float P[kNavPSize]) {
  Mat15 M;
  for (std::uint8_t i = 0; i < 15; ++i) {
    for (std::uint8_t j = 0; j < 15; ++j) M(i, j) = dbl(P[nav_pidx(i, j)]);
  }
  return M;
}
void pack(const Mat15& M, float P[kNavPSize]) {
  for (std::uint8_t i = 0; i < 15; ++i) {
    for (std::uint8_t j = i; j < 15; ++j) P[nav_pidx(i, j)] = static_cast<float>(M(i, j));
  }
}

TEST(NavFilter, UpperTriangleIndexIsDenseAndSymmetric) {
  int seen[kNavPSize] = {};
  for (std::uint8_t i = 0; i < 15; ++i) {
    for (std::uint8_t j = i; j < 15; ++j) {
      ASSERT_LT(nav_pidx(i, j), kNavPSize);
      ++seen[nav_pidx(i, j)];
      EXPECT_EQ(nav_pidx(i, j), nav_pidx(j, i));
    }
  }
  for (int k = 0; k < kNavPSize; ++k) EXPECT_EQ(seen[k], 1) << k;
}

TEST(NavFilter, NominalPredictionMatchesTheDoubleReference) {
  const NavParams prm;
  std::mt19937_64 rng(1);
  double worst = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    const Draw d = random_draw(rng, prm);
    NavNominal f = to_float(d.x);
    nav_predict_nominal(f, prm, imu_of(d));
    const Nominal ref = predict_ref(to_double(to_float(d.x)), d.dtheta, d.dvel, d.T, dbl(prm.gravity_m_s2));
    const Vec15 e = difference(to_double(f), ref);
    worst = std::max(worst, max_abs(e));
  }
  // float rounding of positions of a few metres (1e-7 relative) and of the Exp series (< 1e-7
  // at the 0.1 rad of these draws).
  EXPECT_LT(worst, 2e-6);
}

// Phi of the block maps against the numerical derivative of the discrete nominal propagation:
// x (+) dx propagated, minus the nominal propagated, for +-eps along each error axis. Exact but
// for the two local terms the maps leave out (dv/dbg = T/2 R_mid [dv_b x], dp/dbg = T^2/4 R_mid
// [dv_b x]; docs/onboard.md) and the O(|dtheta|^2) of dtheta/dbg; those blocks are checked
// against that bound instead, and a wrong sign anywhere else fails at 1e-4.
TEST(NavFilter, TransitionMatchesNumericalDifferentiation) {
  const NavParams prm;
  std::mt19937_64 rng(2);
  double worst_exact = 0.0, worst_local = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    const Draw d = random_draw(rng, prm);
    NavNominal f = to_float(d.x);
    const NavPredictTerms t = nav_predict_nominal(f, prm, imu_of(d));
    const Mat15 Phi = onboard_phi(t);
    const Nominal x0 = d.x;
    const Nominal y0 = predict_ref(x0, d.dtheta, d.dvel, d.T, dbl(prm.gravity_m_s2));
    Mat15 num;
    const double eps = 1e-6;
    for (int j = 0; j < 15; ++j) {
      Vec15 e = Vec15::Zero();
      e(j) = eps;
      const Vec15 up = difference(predict_ref(inject(x0, e), d.dtheta, d.dvel, d.T, dbl(prm.gravity_m_s2)), y0);
      const Vec15 dn = difference(predict_ref(inject(x0, -e), d.dtheta, d.dvel, d.T, dbl(prm.gravity_m_s2)), y0);
      num.col(j) = (up - dn) / (2 * eps);
    }
    const Vec3 dvb = d.dvel - d.x.ba * d.T;
    const double local = 0.5 * d.T * dvb.norm() + (d.dtheta - d.x.bg * d.T).squaredNorm() * d.T;
    for (int i = 0; i < 15; ++i) {
      for (int j = 0; j < 15; ++j) {
        const double err = std::abs(Phi(i, j) - num(i, j));
        const bool approximated = j >= kNavDbg && i < kNavDba;  // dp/dbg, dv/dbg
        const bool att_bias = j >= kNavDbg && i >= kNavDtheta && i < kNavDbg;
        if (approximated || att_bias) {
          worst_local = std::max(worst_local, err / local);
        } else {
          worst_exact = std::max(worst_exact, err);
        }
      }
    }
  }
  EXPECT_LT(worst_exact, 1e-4);
  EXPECT_LT(worst_local, 1.0);
}

// The covariance maps of nav_predict_covariance are the congruence with the same Phi.
TEST(NavFilter, CovarianceMapsArePhiPPhiTransposed) {
  NavParams prm;  // no process noise
  for (int i = 0; i < 3; ++i) {
    prm.gyro_noise_psd[i] = prm.gyro_bias_walk_psd[i] = prm.acc_noise_psd[i] = prm.acc_bias_walk_psd[i] = 0.0f;
  }
  std::mt19937_64 rng(3);
  std::normal_distribution<double> nd;
  double worst = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    const Draw d = random_draw(rng, prm);
    NavNominal f = to_float(d.x);
    const NavPredictTerms t = nav_predict_nominal(f, prm, imu_of(d));
    Mat15 A;
    for (int i = 0; i < 15; ++i) {
      for (int j = 0; j < 15; ++j) A(i, j) = nd(rng);
    }
    const Mat15 P0 = mul_t(A, A) / 15.0 + 0.01 * Mat15::Identity();
    float P[kNavPSize];
    pack(P0, P);
    const Mat15 P0f = unpack(P);
    nav_predict_covariance(P, prm, t);
    const Mat15 Phi = onboard_phi(t);
    const Mat15 expected = mul_t(mul(Phi, P0f), Phi);
    worst = std::max(worst, max_abs(Mat15(unpack(P) - expected)) / max_abs(expected));
  }
  EXPECT_LT(worst, 1e-5);
}

// Qd of one period against Van Loan's integral int_0^T e^{F s} G Qc G^T e^{F^T s} ds with F
// frozen (exact: F^4 = 0), by Simpson's rule. The leading term of every block is exact (vv,
// theta-theta, the biases: T Qc; dp-dv T^2/2; dv-dba, dtheta-dbg -R T^2/2 Qc); pp is T^3/4
// against T^3/3 and the higher terms differ.
TEST(NavFilter, ProcessNoiseMatchesVanLoanToLeadingOrder) {
  NavParams prm;
  std::mt19937_64 rng(4);
  int checked = 0;
  for (int n = 0; n < kDraws; ++n) {
    const Draw d = random_draw(rng, prm);
    NavNominal f = to_float(d.x);
    const NavPredictTerms t = nav_predict_nominal(f, prm, imu_of(d));
    float P[kNavPSize] = {};
    nav_predict_covariance(P, prm, t);
    const Mat15 Q = unpack(P);
    Mat3 R;
    for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = dbl(t.Rmid[i]);
    const Vec3 a = Vec3(dbl(t.dv_ned[0]), dbl(t.dv_ned[1]), dbl(t.dv_ned[2])) / dbl(t.T);
    Mat15 F = Mat15::Zero();
    F.block<3, 3>(kNavDp, kNavDv) = Mat3::Identity();
    Mat3 ax;
    ax << 0, -a(2), a(1), a(2), 0, -a(0), -a(1), a(0), 0;
    F.block<3, 3>(kNavDv, kNavDtheta) = -ax;
    F.block<3, 3>(kNavDv, kNavDba) = -R;
    F.block<3, 3>(kNavDtheta, kNavDbg) = -R;
    Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
    G.block<3, 3>(kNavDv, 0) = -R;
    G.block<3, 3>(kNavDtheta, 3) = -R;
    G.block<3, 3>(kNavDba, 6) = Mat3::Identity();
    G.block<3, 3>(kNavDbg, 9) = Mat3::Identity();
    Eigen::Matrix<double, 12, 1> qc;
    for (int i = 0; i < 3; ++i) {
      qc(i) = dbl(prm.acc_noise_psd[i]);
      qc(3 + i) = dbl(prm.gyro_noise_psd[i]);
      qc(6 + i) = dbl(prm.acc_bias_walk_psd[i]);
      qc(9 + i) = dbl(prm.gyro_bias_walk_psd[i]);
    }
    Mat15 GQG = Mat15::Zero();
    for (int i = 0; i < 15; ++i) {
      for (int j = 0; j < 15; ++j) {
        for (int k = 0; k < 12; ++k) GQG(i, j) += G(i, k) * qc(k) * G(j, k);
      }
    }
    Mat15 VL = Mat15::Zero();
    const int steps = 64;
    for (int k = 0; k <= steps; ++k) {
      const double s = static_cast<double>(t.T) * k / steps;
      const Mat15 F2 = mul(F, F);
      const Mat15 E = Mat15::Identity() + F * s + F2 * s * s / 2 + mul(F2, F) * s * s * s / 6;
      const double w = (k == 0 || k == steps) ? 1 : (k % 2 == 1 ? 4 : 2);
      VL += w * mul_t(mul(E, GQG), E);
    }
    VL *= static_cast<double>(t.T) / (3.0 * steps);
    // Leading blocks, relative to the block's scale.
    const auto rel = [&](int r, int c, int n_r, int n_c) {
      double e = 0.0, m = 0.0;
      for (int i = r; i < r + n_r; ++i) {
        for (int j = c; j < c + n_c; ++j) {
          e = std::max(e, std::abs(Q(i, j) - VL(i, j)));
          m = std::max(m, std::abs(VL(i, j)));
        }
      }
      return e / m;
    };
    EXPECT_LT(rel(kNavDv, kNavDv, 3, 3), 0.02) << n;  // its T^3 share from the acc bias walk differs
    EXPECT_LT(rel(kNavDtheta, kNavDtheta, 3, 3), 0.05) << n;
    EXPECT_LT(rel(kNavDba, kNavDba, 3, 3), 1e-5) << n;
    EXPECT_LT(rel(kNavDbg, kNavDbg, 3, 3), 1e-5) << n;
    EXPECT_LT(rel(kNavDp, kNavDv, 3, 3), 0.05) << n;
    EXPECT_LT(rel(kNavDv, kNavDba, 3, 3), 0.02) << n;
    EXPECT_LT(rel(kNavDtheta, kNavDbg, 3, 3), 0.02) << n;
    EXPECT_LT(rel(kNavDp, kNavDp, 3, 3), 0.3) << n;
    ++checked;
  }
  EXPECT_EQ(checked, kDraws);
}

TEST(NavFilter, MagnetometerRowsMatchNumericalDifferentiation) {
  NavParams prm;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_h = 0.0, worst_H = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    // An inclined field of any heading (the default A-2 field is horizontal).
    const Vec3 m = Vec3(u(rng), u(rng), u(rng)).normalized();
    for (int i = 0; i < 3; ++i) prm.mag_ned[i] = static_cast<float>(m(i));
    const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    float qf[4] = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
    float R[9], b[3], H[9];
    nav_rotation_from_quaternion(qf, R);
    nav_mag_model(R, prm, b, H);
    const Eigen::Quaterniond qd(dbl(qf[0]), dbl(qf[1]), dbl(qf[2]), dbl(qf[3]));
    const Vec3 md(dbl(prm.mag_ned[0]), dbl(prm.mag_ned[1]), dbl(prm.mag_ned[2]));
    const auto h = [&](const Vec3& dth) { return Vec3((exp_q(dth) * qd).toRotationMatrix().transpose() * md); };
    const Vec3 h0 = h(Vec3::Zero());
    for (int i = 0; i < 3; ++i) worst_h = std::max(worst_h, std::abs(static_cast<double>(b[i]) - h0(i)));
    for (int j = 0; j < 3; ++j) {
      Vec3 e = Vec3::Zero();
      e(j) = 1e-6;
      const Vec3 col = (h(e) - h(-e)) / 2e-6;
      for (int i = 0; i < 3; ++i) worst_H = std::max(worst_H, std::abs(static_cast<double>(H[3 * i + j]) - col(i)));
    }
  }
  EXPECT_LT(worst_h, 1e-6);
  EXPECT_LT(worst_H, 1e-5);
}

// The field of a reading age_s old (nav_mag_referred): against the exact Exp(w) b and its
// bias Jacobian against numerical differentiation.
TEST(NavFilter, MagnetometerReferralMatchesExpAndItsBiasJacobian) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_b = 0.0, worst_H = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    const Vec3 b = Vec3(u(rng), u(rng), u(rng)).normalized();
    const Vec3 dth = 0.05 * Vec3(u(rng), u(rng), u(rng));  // up to 1 rad/s over 50 ms
    const Vec3 bg = 0.05 * Vec3(u(rng), u(rng), u(rng));
    const double age = 0.1 * 0.5 * (u(rng) + 1);
    float bf[3], df[3], gf[3];
    for (int i = 0; i < 3; ++i) {
      bf[i] = static_cast<float>(b(i));
      df[i] = static_cast<float>(dth(i));
      gf[i] = static_cast<float>(bg(i));
    }
    float then[3], Hg[9];
    nav_mag_referred(bf, df, gf, static_cast<float>(age), then, Hg);
    const auto exact = [&](const Vec3& g) { return Vec3(exp_q(dth - g * age) * b); };
    const Vec3 e0 = exact(bg);
    // First order in w: the neglected part is |w|^2 / 2 (w up to 0.1 rad here).
    const double w2 = (dth - bg * age).squaredNorm();
    for (int i = 0; i < 3; ++i) worst_b = std::max(worst_b, std::abs(dbl(then[i]) - e0(i)) / std::max(1e-6, w2));
    for (int j = 0; j < 3; ++j) {
      Vec3 d = Vec3::Zero();
      d(j) = 1e-6;
      const Vec3 col = (exact(bg + d) - exact(bg - d)) / 2e-6;
      for (int i = 0; i < 3; ++i) {
        worst_H = std::max(worst_H, std::abs(dbl(Hg[3 * i + j]) - col(i)) / (age * std::max(1e-3, std::sqrt(w2))));
      }
    }
  }
  EXPECT_LT(worst_b, 0.6);  // |Exp(w) b - (b + w x b)| <= |w|^2 / 2
  EXPECT_LT(worst_H, 1.5);  // the Jacobian of the first-order form, off by O(age |w|)
}

// The exact ray in double: the first wall at the nominal, then the distance to that wall.
struct RayRef {
  int axis{0};
  double plane{0.0};
  double t{0.0};
};
RayRef first_wall(const NavParams& prm, const Vec3& p, const Mat3& R, int sensor) {
  Vec3 e = Vec3::Zero();
  e(sensor / 2) = sensor % 2 == 0 ? 1.0 : -1.0;
  const Vec3 d = R * e;
  const Vec3 o = p + prm.ir_offset_m[sensor] * d;
  const double high[3] = {dbl(prm.room_m[0]), dbl(prm.room_m[1]), 0.0};
  const double low[3] = {0.0, 0.0, -static_cast<double>(prm.room_m[2])};
  RayRef best{-1, 0.0, 0.0};
  for (int k = 0; k < 3; ++k) {
    if (d(k) == 0.0) continue;
    const double c = d(k) > 0 ? high[k] : low[k];
    const double t = (c - o(k)) / d(k);
    if (best.axis < 0 || t < best.t) best = {k, c, t};
  }
  return best;
}
double ray_to(const NavParams& prm, const Vec3& p, const Mat3& R, int sensor, int axis, double plane) {
  Vec3 e = Vec3::Zero();
  e(sensor / 2) = sensor % 2 == 0 ? 1.0 : -1.0;
  const Vec3 d = R * e;
  const Vec3 o = p + prm.ir_offset_m[sensor] * d;
  return (plane - o(axis)) / d(axis);
}

TEST(NavFilter, IrRowsMatchNumericalDifferentiationOnEveryWall) {
  const NavParams prm;
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_h = 0.0, worst_H = 0.0;
  int walls[3][2] = {};
  int valid = 0;
  for (int n = 0; n < 6 * kDraws; ++n) {
    const int sensor = n % 6;
    Nominal x;
    x.p = Vec3(0.2 + 3.6 * 0.5 * (u(rng) + 1), 0.2 + 3.6 * 0.5 * (u(rng) + 1), -0.2 - 3.6 * 0.5 * (u(rng) + 1));
    x.ba = x.bg = Vec3::Zero();
    // Every other draw a reading age_s old: the range from p - v age, and the row's dv_k entry.
    const double age = (n / 6) % 2 == 0 ? 0.0 : 0.1 * 0.5 * (u(rng) + 1);
    x.v = age > 0.0 ? Vec3(u(rng), u(rng), u(rng)) : Vec3::Zero();
    x.q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const NavNominal f = to_float(x);
    float R[9];
    nav_rotation_from_quaternion(f.q, R);
    float h = 0.0f;
    NavRow H;
    const bool ok = nav_ir_model(f, R, prm, static_cast<std::uint8_t>(sensor), h, H, static_cast<float>(age));
    const Nominal xd = to_double(f);
    const Mat3 Rd = xd.q.toRotationMatrix();
    const RayRef wall = first_wall(prm, xd.p, Rd, sensor);  // assigned at the nominal of now
    const double t_then = ray_to(prm, Vec3(xd.p - xd.v * age), Rd, sensor, wall.axis, wall.plane);
    const RayRef ref{wall.axis, wall.plane, t_then};
    Vec3 e = Vec3::Zero();
    e(sensor / 2) = sensor % 2 == 0 ? 1.0 : -1.0;
    const double dk = (Rd * e)(ref.axis);
    const bool ref_ok = std::abs(dk) >= 0.01 && ref.t > 0;
    ASSERT_EQ(ok, ref_ok) << n;
    if (!ok) continue;
    ++valid;
    ++walls[ref.axis][ref.plane == 0.0 ? 0 : 1];
    worst_h = std::max(worst_h, std::abs(static_cast<double>(h) - ref.t) / std::max(1.0, ref.t));
    Vec15 Hf = Vec15::Zero();
    for (int k = 0; k < H.n; ++k) Hf(H.idx[k]) = dbl(H.val[k]);
    Vec15 Hn = Vec15::Zero();
    for (int j = 0; j < 15; ++j) {
      Vec15 d = Vec15::Zero();
      d(j) = 1e-7;
      const Nominal up = inject(xd, d), dn = inject(xd, -d);
      Hn(j) = (ray_to(prm, Vec3(up.p - up.v * age), up.q.toRotationMatrix(), sensor, ref.axis, ref.plane) -
               ray_to(prm, Vec3(dn.p - dn.v * age), dn.q.toRotationMatrix(), sensor, ref.axis, ref.plane)) / 2e-7;
    }
    worst_H = std::max(worst_H, max_abs(Vec15(Hf - Hn)) / std::max(1.0, max_abs(Hn)));
  }
  EXPECT_GT(valid, 3 * kDraws);
  for (int k = 0; k < 3; ++k) {
    for (int s = 0; s < 2; ++s) EXPECT_GT(walls[k][s], 20) << "axis " << k << " side " << s;
  }
  EXPECT_LT(worst_h, 1e-5);
  EXPECT_LT(worst_H, 1e-4);
}

// One scalar update against the textbook Kalman update in double (same prior, same row).
TEST(NavFilter, ScalarUpdateIsTheKalmanUpdate) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd;
  double worst_P = 0.0, worst_x = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    Mat15 A;
    for (int i = 0; i < 15; ++i) {
      for (int j = 0; j < 15; ++j) A(i, j) = nd(rng);
    }
    const Mat15 P0 = mul_t(A, A) / 15.0 + 0.01 * Mat15::Identity();
    NavState s;
    pack(P0, s.P);
    for (int i = 0; i < 15; ++i) s.dx[i] = static_cast<float>(0.1 * nd(rng));
    const Mat15 Pf = unpack(s.P);
    Vec15 dx0;
    for (int i = 0; i < 15; ++i) dx0(i) = dbl(s.dx[i]);
    NavRow row;
    row.n = 3;
    bool used[15] = {};
    Vec15 h = Vec15::Zero();
    for (int k = 0; k < 3; ++k) {
      std::uint8_t idx;
      do {
        idx = static_cast<std::uint8_t>(rng() % 15);
      } while (used[idx]);
      used[idx] = true;
      row.idx[k] = idx;
      row.val[k] = static_cast<float>(nd(rng));
      h(idx) = dbl(row.val[k]);
    }
    const double y0 = nd(rng), r = 0.05;
    ASSERT_EQ(nav_scalar_update(s, row, static_cast<float>(y0), static_cast<float>(r), 0.0f), NavUpdate::accepted);
    const Vec15 Ph = mul(Pf, h);
    const double S = h.dot(Ph) + r;
    const Vec15 K = Ph / S;
    const Vec15 dx = dx0 + K * (y0 - h.dot(dx0));
    const Mat15 P1 = Pf - S * outer(K, K);
    worst_P = std::max(worst_P, max_abs(Mat15(unpack(s.P) - P1)) / max_abs(Pf));
    for (int i = 0; i < 15; ++i) worst_x = std::max(worst_x, std::abs(static_cast<double>(s.dx[i]) - dx(i)));
    // The gate: an innovation of 4 sigma is rejected at chi2 = 10.83, 3 sigma accepted.
    NavState g = s;
    const double S1 = h.dot(mul(unpack(g.P), h)) + r;
    double hdx = 0.0;
    for (int k = 0; k < 3; ++k) hdx += static_cast<double>(row.val[k] * g.dx[row.idx[k]]);
    EXPECT_EQ(nav_scalar_update(g, row, static_cast<float>(4.0 * std::sqrt(S1) + hdx), static_cast<float>(r), 10.83f),
              NavUpdate::rejected);
    EXPECT_EQ(nav_scalar_update(g, row, static_cast<float>(3.0 * std::sqrt(S1) + hdx), static_cast<float>(r), 10.83f),
              NavUpdate::accepted);
  }
  EXPECT_LT(worst_P, 1e-5);
  EXPECT_LT(worst_x, 1e-5);
}

// The magnetometer's two projected scalar updates are the three sequential scalar updates of
// one linearisation point (= the 3-D update): same error estimate, same covariance.
TEST(NavFilter, MagnetometerTwoScalarUpdatesEqualTheThreeAxes) {
  NavParams prm;
  std::mt19937_64 rng(10);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_P = 0.0, worst_x = 0.0, worst_nis = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    const Vec3 m = Vec3(u(rng), u(rng), u(rng)).normalized();
    for (int i = 0; i < 3; ++i) {
      prm.mag_ned[i] = static_cast<float>(m(i));
      prm.mag_var[i] = static_cast<float>(1e-5 + 1e-4 * 0.5 * (u(rng) + 1));
    }
    Mat15 A;
    for (int i = 0; i < 15; ++i) {
      for (int j = 0; j < 15; ++j) A(i, j) = nd(rng);
    }
    const Mat15 P0 = 1e-3 * (mul_t(A, A) / 15.0 + 0.01 * Mat15::Identity());
    NavState s;
    NavNominal x;
    const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    x.q[0] = static_cast<float>(q.w());
    x.q[1] = static_cast<float>(q.x());
    x.q[2] = static_cast<float>(q.y());
    x.q[3] = static_cast<float>(q.z());
    float P[kNavPSize];
    pack(P0, P);
    nav_init(s, x, P);
    for (int i = 0; i < 15; ++i) s.dx[i] = static_cast<float>(0.01 * nd(rng));
    NavState ref = s;
    float b[3], H[9];
    nav_mag_model(s.R, prm, b, H);
    float z[3];
    for (int i = 0; i < 3; ++i) z[i] = b[i] + static_cast<float>(0.01 * nd(rng));
    const float norm = std::sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
    for (float& v : z) v /= norm;
    float zs[3] = {2000.0f * z[0], 2000.0f * z[1], 2000.0f * z[2]};  // any unit
    ASSERT_EQ(nav_update_mag(s, prm, zs), NavUpdate::accepted);
    double nis_ref = 0.0;
    for (int i = 0; i < 3; ++i) {
      NavRow row;
      row.n = 3;
      for (int j = 0; j < 3; ++j) {
        row.idx[j] = static_cast<std::uint8_t>(kNavDtheta + j);
        row.val[j] = H[3 * i + j];
      }
      ASSERT_EQ(nav_scalar_update(ref, row, z[i] - b[i], prm.mag_var[i], 0.0f), NavUpdate::accepted);
      nis_ref += static_cast<double>(ref.last_nis);
    }
    const Mat15 Ps = unpack(s.P), Pr = unpack(ref.P);
    worst_P = std::max(worst_P, max_abs(Mat15(Ps - Pr)) / max_abs(P0));
    for (int i = 0; i < 15; ++i) {
      worst_x = std::max(worst_x, std::abs(static_cast<double>(s.dx[i] - ref.dx[i])) / 0.01);
    }
    // The NIS of the third (information-free) combination is left out: the two NIS are at most the
    // three.
    worst_nis = std::max(worst_nis, static_cast<double>(s.last_nis) - nis_ref);
  }
  EXPECT_LT(worst_P, 1e-4);
  EXPECT_LT(worst_x, 1e-3);
  EXPECT_LT(worst_nis, 1e-3);
}

TEST(NavFilter, IntegerAndConversionHelpersMatchTheirArithmetic) {
  // nav_accumulate: exact int32 sums, slots saturating at 65535.
  NavAccumulator acc;
  std::mt19937_64 rng(8);
  std::int64_t gs[3] = {0, 0, 0}, as[3] = {0, 0, 0};
  for (int k = 0; k < 70000; ++k) {
    std::int16_t g[3], a[3];
    for (int i = 0; i < 3; ++i) {
      g[i] = static_cast<std::int16_t>(static_cast<int>(rng() % 2047) - 1023);
      a[i] = static_cast<std::int16_t>(static_cast<int>(rng() % 2047) - 1023);
      gs[i] += g[i];
      as[i] += a[i];
    }
    nav_accumulate(acc, g, a);
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(acc.gyro_counts[i], gs[i]);
    EXPECT_EQ(acc.acc_counts[i], as[i]);
  }
  EXPECT_EQ(acc.slots, 65535u);
  // The raw-ADC form equals nav_accumulate of counts_minus_zero over the whole 10-bit range.
  {
    NavAccumulator a1, a2;
    for (int k = 0; k < 5000; ++k) {
      std::uint16_t raw[6], zero[6];
      std::int16_t g[3], a[3];
      for (int i = 0; i < 6; ++i) {
        raw[i] = static_cast<std::uint16_t>(rng() % 1024);
        zero[i] = static_cast<std::uint16_t>(k % 7 == 0 ? (i % 2 == 0 ? 0 : 1023) : rng() % 1024);
      }
      for (int i = 0; i < 3; ++i) {
        g[i] = counts_minus_zero(raw[i], zero[i]);
        a[i] = counts_minus_zero(raw[3 + i], zero[3 + i]);
      }
      nav_accumulate(a1, g, a);
      nav_accumulate_adc(a2, raw, zero);
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(a1.gyro_counts[i], a2.gyro_counts[i]);
      EXPECT_EQ(a1.acc_counts[i], a2.acc_counts[i]);
    }
    EXPECT_EQ(a1.slots, a2.slots);
  }
  nav_accumulator_reset(acc);
  EXPECT_EQ(acc.slots, 0u);
  EXPECT_EQ(acc.gyro_counts[2], 0);

  // Counts to increments: App. C scales times the slot period.
  const NavParams prm;
  acc.gyro_counts[0] = 1000;
  acc.gyro_counts[1] = -2000;
  acc.gyro_counts[2] = 37;
  acc.acc_counts[0] = -3200;
  acc.acc_counts[1] = 15;
  acc.acc_counts[2] = -3264;  // 32 slots at -1 g
  acc.slots = 32;
  const NavImu imu = nav_imu_from_counts(prm, acc);
  const double dt = 2620.8e-6, pi = 3.14159265358979323846;
  EXPECT_NEAR(imu.dt_s, 32 * dt, 1e-8);
  EXPECT_NEAR(imu.dtheta_rad[0], 1000 * 720 * pi / (457 * 180) * dt, 1e-6);
  EXPECT_NEAR(imu.dtheta_rad[1], -2000 * 720 * pi / (437 * 180) * dt, 1e-6);
  EXPECT_NEAR(imu.dtheta_rad[2], 37 * 720 * pi / (696 * 180) * dt, 1e-7);
  EXPECT_NEAR(imu.dvel_m_s[2], -3264 * 9.8065 / 100 * dt, 1e-6);
  EXPECT_NEAR(imu.dvel_m_s[2] / imu.dt_s, -10.0, 0.01);

  // Readings pushed during a period: sums, counts, slot indices; their means and ages.
  nav_accumulator_reset(acc);
  double mag_sum[3] = {0, 0, 0}, mag_idx = 0, ir_sum = 0, ir_idx = 0;
  int mag_n = 0, ir_n = 0;
  const std::int16_t zero3[3] = {0, 0, 0};
  for (int k = 0; k < 34; ++k) {
    nav_accumulate(acc, zero3, zero3);
    if (k % 4 == 1) {
      const std::int16_t m[3] = {static_cast<std::int16_t>(1000 + k), static_cast<std::int16_t>(-32768 + k),
                                 static_cast<std::int16_t>(32767 - k)};
      nav_accumulate_mag(acc, m);
      for (int i = 0; i < 3; ++i) mag_sum[i] += m[i];
      mag_idx += acc.slots;
      ++mag_n;
    }
    if (k % 5 == 0) {
      const auto c = static_cast<std::uint16_t>(300 + 7 * k);
      nav_accumulate_ir(acc, 3, c);
      nav_accumulate_ir(acc, 4, 0);  // nothing seen: not a reading
      ir_sum += c;
      ir_idx += acc.slots;
      ++ir_n;
    }
  }
  EXPECT_EQ(acc.mag_n, mag_n);
  EXPECT_EQ(acc.ir_n[3], ir_n);
  EXPECT_EQ(acc.ir_n[4], 0);
  NavMeasurements meas;
  nav_measurements_from_counts(prm, acc, meas);
  EXPECT_EQ(meas.mag_count, mag_n);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(meas.mag[i], mag_sum[i] / mag_n, 1e-3);
  EXPECT_NEAR(meas.mag_age_s, (34.0 - mag_idx / mag_n) * dt, 1e-7);
  EXPECT_EQ(meas.ir_count[3], ir_n);
  EXPECT_EQ(meas.ir_count[4], 0);
  EXPECT_NEAR(meas.ir_m[3], 905.65 / (ir_sum / ir_n) - 0.015, 1e-6);
  EXPECT_NEAR(meas.ir_age_s[3], (34.0 - ir_idx / ir_n) * dt, 1e-7);
  for (int k = 0; k < 300; ++k) nav_accumulate_ir(acc, 0, 1023);
  EXPECT_EQ(acc.ir_n[0], 255);  // saturates: the sum stays a sum of 255 readings
  EXPECT_EQ(acc.ir_counts[0], 255 * 1023);

  // The IR curve inverted (App. C) and 1/sqrt.
  for (std::uint16_t c = 1; c <= 1023; ++c) {
    EXPECT_NEAR(nav_ir_range_from_counts(c, 905.65f, -0.015f), 905.65 / c - 0.015, 1e-6 * (905.65 / c));
  }
  EXPECT_LT(nav_ir_range_from_counts(0, 905.65f, -0.015f), 0.0f);
  for (double x = 1e-12; x < 1e12; x *= 1.37) {
    const float r = nav_rsqrt(static_cast<float>(x));
    EXPECT_NEAR(static_cast<double>(r) * std::sqrt(static_cast<double>(static_cast<float>(x))), 1.0, 5e-7) << x;
  }
}

// Injection adds the error to the nominal with the filter's convention, R_true = Exp(dtheta) R.
TEST(NavFilter, InjectionFollowsTheErrorConvention) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < kDraws; ++n) {
    Nominal x;
    x.p = Vec3(u(rng), u(rng), u(rng));
    x.v = Vec3(u(rng), u(rng), u(rng));
    x.ba = 0.1 * Vec3(u(rng), u(rng), u(rng));
    x.bg = 0.1 * Vec3(u(rng), u(rng), u(rng));
    x.q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    NavState s;
    const NavNominal f = to_float(x);
    float P[kNavPSize] = {};
    nav_init(s, f, P);
    Vec15 d;
    for (int i = 0; i < 15; ++i) {
      d(i) = 0.05 * u(rng);
      s.dx[i] = static_cast<float>(d(i));
    }
    nav_inject(s);
    const Vec15 got = difference(to_double(s.x), inject(to_double(f), d));
    EXPECT_LT(max_abs(got), 1e-6) << n;
    for (int i = 0; i < 15; ++i) EXPECT_EQ(s.dx[i], 0.0f);
    float R[9];
    nav_rotation_from_quaternion(s.x.q, R);
    for (int i = 0; i < 9; ++i) EXPECT_EQ(R[i], s.R[i]);
  }
}

}  // namespace
}  // namespace quadnav::onboard
