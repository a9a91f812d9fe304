#include "quadnav/onboard/nav_filter.hpp"

namespace quadnav {
namespace onboard {
namespace {

inline bool finite(float v) { return v - v == 0.0f; }  // false for inf and NaN

// Hamilton product r = a b (w x y z).
void quat_mul(const float a[4], const float b[4], float r[4]) {
  r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// Exp of a rotation vector as a unit quaternion, [cos(|v|/2), sin(|v|/2) v/|v|], by its series in
// |v|^2 (error < 2e-5 at |v| = 1 rad, below 1e-7 at the 0.4 rad of a 50-ms step at 8 rad/s).
void quat_exp(const float v[3], float e[4]) {
  const float n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  e[0] = 1.0f - n2 * (0.125f - n2 * (1.0f / 384.0f));
  const float s = 0.5f - n2 * ((1.0f / 48.0f) - n2 * (1.0f / 3840.0f));
  e[1] = s * v[0];
  e[2] = s * v[1];
  e[3] = s * v[2];
}

void quat_normalise(float q[4]) {
  const float k = nav_rsqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (uint8_t i = 0; i < 4; ++i) q[i] *= k;
}

// Column s of the symmetric P in the upper-triangle storage: P(i, s) for i = 0..14 is at
// idx(i, s) = off(i) + s while i < s (off(i + 1) = off(i) + 14 - i), then off(s) + i.
inline void column(const float P[kNavPSize], uint8_t s, float out[kNavStates]) {
  uint8_t n = s;
  for (uint8_t i = 0; i < kNavStates; ++i) {
    out[i] = P[n];
    n = static_cast<uint8_t>(n + (i < s ? 14 - i : 1));
  }
}

// x_B <- x_B + M x_S for the three rows B = b..b+2 and three sources S = s..s+2 (disjoint from
// B), plus optionally x_B += -[u x] x_U for three more sources U = su..su+2 (a skew block, 6
// non-zeros), as the congruence P <- E P E^T on the upper triangle:
//   P'(B, j) = P(B, j) + Y(:, j) for j outside B, with Y = M P(S, :) (+ -[u x] P(U, :)),
//   P'(B, B) = P(B, B) + Y(:, B) + Y(:, B)^T + Y(:, S) M^T (+ Y(:, U) (-[u x])^T).
// M is 3 x 3 row-major; diagonal: M = m I (M unused).
struct BlockMap {
  uint8_t b{0};
  uint8_t s{0};
  const float* M{nullptr};
  float m{0.0f};       // M = m I when M is null
  uint8_t su{0xFF};    // 0xFF: no skew block
  const float* u{nullptr};
};

// Row r of -[u x]: entries at columns (r + 1) % 3 and (r + 2) % 3 (the diagonal is zero):
// -[u x] = [[0, u2, -u1], [-u2, 0, u0], [u1, -u0, 0]].
inline void skew_row(const float* u, uint8_t r, float& e1, float& e2) {
  const uint8_t a1 = static_cast<uint8_t>((r + 1) % 3), a2 = static_cast<uint8_t>((r + 2) % 3);
  e1 = u[a2];
  e2 = -u[a1];
}

inline float map_entry(const BlockMap& bm, uint8_t r, uint8_t k) {
  if (bm.M == nullptr) return r == k ? bm.m : 0.0f;
  return bm.M[3 * r + k];
}

void block_map(float P[kNavPSize], const BlockMap& bm) {
  float Y[3][kNavStates];
  float col[kNavStates];
  for (uint8_t k = 0; k < 3; ++k) {
    column(P, static_cast<uint8_t>(bm.s + k), col);
    if (bm.M == nullptr) {
      for (uint8_t j = 0; j < kNavStates; ++j) Y[k][j] = bm.m * col[j];
      continue;
    }
    for (uint8_t r = 0; r < 3; ++r) {
      const float m = bm.M[3 * r + k];
      if (k == 0) {
        for (uint8_t j = 0; j < kNavStates; ++j) Y[r][j] = m * col[j];
      } else {
        for (uint8_t j = 0; j < kNavStates; ++j) Y[r][j] += m * col[j];
      }
    }
  }
  if (bm.su != 0xFF) {
    for (uint8_t k = 0; k < 3; ++k) {
      column(P, static_cast<uint8_t>(bm.su + k), col);
      // Column k of -[u x] has non-zeros in rows (k + 1) % 3 (value -u_{(k+2)%3}) and (k + 2) % 3
      // (value +u_{(k+1)%3}).
      const uint8_t r1 = static_cast<uint8_t>((k + 1) % 3), r2 = static_cast<uint8_t>((k + 2) % 3);
      const float m1 = -bm.u[r2], m2 = bm.u[r1];
      for (uint8_t j = 0; j < kNavStates; ++j) {
        Y[r1][j] += m1 * col[j];
        Y[r2][j] += m2 * col[j];
      }
    }
  }
  for (uint8_t r = 0; r < 3; ++r) {
    for (uint8_t c = r; c < 3; ++c) {
      float z = Y[r][bm.b + c] + Y[c][bm.b + r];
      if (bm.M == nullptr) {
        z += Y[r][bm.s + c] * bm.m;
      } else {
        for (uint8_t k = 0; k < 3; ++k) z += Y[r][bm.s + k] * bm.M[3 * c + k];
      }
      if (bm.su != 0xFF) {
        float e1, e2;
        skew_row(bm.u, c, e1, e2);
        z += Y[r][bm.su + (c + 1) % 3] * e1 + Y[r][bm.su + (c + 2) % 3] * e2;
      }
      P[nav_pidx(static_cast<uint8_t>(bm.b + r), static_cast<uint8_t>(bm.b + c))] += z;
    }
  }
  // Row b + r of the upper triangle outside the block: P(j, b + r) for j < b (column walk),
  // P(b + r, j) for j > b + 2 (contiguous).
  for (uint8_t r = 0; r < 3; ++r) {
    const uint8_t row = static_cast<uint8_t>(bm.b + r);
    uint8_t n = row;
    for (uint8_t j = 0; j < bm.b; ++j) {
      P[n] += Y[r][j];
      n = static_cast<uint8_t>(n + 14 - j);
    }
    n = static_cast<uint8_t>(nav_pidx(row, row) + (3 - r));
    for (uint8_t j = static_cast<uint8_t>(bm.b + 3); j < kNavStates; ++j) P[n++] += Y[r][j];
  }
}

// The same map on a vector.
void block_map_vector(float dx[kNavStates], const BlockMap& bm) {
  float y[3];
  for (uint8_t r = 0; r < 3; ++r) {
    y[r] = 0.0f;
    for (uint8_t k = 0; k < 3; ++k) y[r] += map_entry(bm, r, k) * dx[bm.s + k];
    if (bm.su != 0xFF) {
      float e1, e2;
      skew_row(bm.u, r, e1, e2);
      y[r] += e1 * dx[bm.su + (r + 1) % 3] + e2 * dx[bm.su + (r + 2) % 3];
    }
  }
  for (uint8_t r = 0; r < 3; ++r) dx[bm.b + r] += y[r];
}

// The block maps of one period (docs/onboard.md): F of the error state, frozen over the period
// (nav_mekf_model.hpp), dp_dot = dv, dv_dot = -[a x] dtheta - R dba, dtheta_dot = -R dbg, applied
// in the order p += T/2 v; v += -T R_mid ba - [dv_ned x] theta; theta += -T R_mid g; p += T/2 v.
// This is exp(F T) but for its local T^2 term of dv/dbg and T^3 term of dp/dbg (their share of
// one period; the coupling builds up over the periods through dtheta).
struct PeriodMaps {
  float CT[9];  // -T R_mid
  BlockMap pos, vel, att;
};

void period_maps(const NavPredictTerms& t, PeriodMaps& m) {
  for (uint8_t i = 0; i < 9; ++i) m.CT[i] = -t.T * t.Rmid[i];
  m.pos.b = kNavDp;  // (6-30a..c) in NED: dp_dot = dv
  m.pos.s = kNavDv;
  m.pos.m = 0.5f * t.T;
  m.vel.b = kNavDv;  // (6-30d..f) in NED: dv_dot = -R dba - [(R f) x] dtheta, times T
  m.vel.s = kNavDba;
  m.vel.M = m.CT;
  m.vel.su = kNavDtheta;
  m.vel.u = t.dv_ned;
  m.att.b = kNavDtheta;  // (6-30j..l) on the error: dtheta_dot = -R dbg
  m.att.s = kNavDbg;
  m.att.M = m.CT;
}

// y = R^T x (R row-major).
inline void mul_rt(const float R[9], const float x[3], float y[3]) {
  for (uint8_t i = 0; i < 3; ++i) y[i] = R[i] * x[0] + R[3 + i] * x[1] + R[6 + i] * x[2];
}

// y = R x.
inline void mul_r(const float R[9], const float x[3], float y[3]) {
  for (uint8_t i = 0; i < 3; ++i) y[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
}

// The upper triangle (00 01 02 11 12 22) of k R diag(d) R^T.
void rotated_diagonal(const float R[9], const float d[3], float k, float out[6]) {
  uint8_t n = 0;
  for (uint8_t i = 0; i < 3; ++i) {
    for (uint8_t j = i; j < 3; ++j) {
      float s = 0.0f;
      for (uint8_t m = 0; m < 3; ++m) s += R[3 * i + m] * d[m] * R[3 * j + m];
      out[n++] = k * s;
    }
  }
}

// P(B, B) += Q for the 3 x 3 block at b (Q's upper triangle as rotated_diagonal's).
void add_block(float P[kNavPSize], uint8_t b, const float Q[6]) {
  uint8_t n = 0;
  for (uint8_t i = 0; i < 3; ++i) {
    for (uint8_t j = i; j < 3; ++j) P[nav_pidx(static_cast<uint8_t>(b + i), static_cast<uint8_t>(b + j))] += Q[n++];
  }
}

}  // namespace

namespace {

// 1/sqrt(x) after `steps` Newton steps from the bit estimate (relative error 3.4e-2, 1.7e-3,
// 4.4e-6, then float's 6e-8).
float rsqrt_steps(float x, uint8_t steps) {
  union {
    float f;
    uint32_t u;
  } v;
  v.f = x;
  v.u = 0x5f3759dfu - (v.u >> 1);
  float y = v.f;
  for (uint8_t i = 0; i < steps; ++i) y = y * (1.5f - 0.5f * x * y * y);
  return y;
}

}  // namespace

float nav_rsqrt(float x) { return rsqrt_steps(x, 3); }

// (3-5) from the quaternion.
void nav_rotation_from_quaternion(const float q[4], float R[9]) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z;
  const float wx = w * x, wy = w * y, wz = w * z;
  R[0] = 1.0f - 2.0f * (yy + zz);
  R[1] = 2.0f * (xy - wz);
  R[2] = 2.0f * (xz + wy);
  R[3] = 2.0f * (xy + wz);
  R[4] = 1.0f - 2.0f * (xx + zz);
  R[5] = 2.0f * (yz - wx);
  R[6] = 2.0f * (xz - wy);
  R[7] = 2.0f * (yz + wx);
  R[8] = 1.0f - 2.0f * (xx + yy);
}

void nav_init(NavState& s, const NavNominal& x, const float P_upper[kNavPSize]) {
  s.x = x;
  for (uint8_t i = 0; i < kNavStates; ++i) s.dx[i] = 0.0f;
  s.mag = NavCounters{};
  for (uint8_t i = 0; i < 6; ++i) s.ir[i] = NavCounters{};
  s.last_nis = 0.0f;
  quat_normalise(s.x.q);
  nav_rotation_from_quaternion(s.x.q, s.R);
  for (uint8_t i = 0; i < kNavPSize; ++i) s.P[i] = P_upper[i];
}

void nav_diagonal_covariance(const float sigma[kNavStates], float P_upper[kNavPSize]) {
  for (uint8_t i = 0; i < kNavPSize; ++i) P_upper[i] = 0.0f;
  for (uint8_t i = 0; i < kNavStates; ++i) P_upper[nav_pidx(i, i)] = sigma[i] * sigma[i];
}

NavImu nav_imu_from_counts(const NavParams& prm, const NavAccumulator& acc) {
  NavImu imu;
  imu.dt_s = static_cast<float>(acc.slots) * prm.slot_dt_s;
  const float ka = prm.acc_m_s2_per_count * prm.slot_dt_s;
  for (uint8_t i = 0; i < 3; ++i) {
    imu.dtheta_rad[i] = static_cast<float>(acc.gyro_counts[i]) * (prm.gyro_rad_s_per_count[i] * prm.slot_dt_s);
    imu.dvel_m_s[i] = static_cast<float>(acc.acc_counts[i]) * ka;
  }
  return imu;
}

NavPredictTerms nav_predict_nominal(NavNominal& x, const NavParams& prm, const NavImu& imu) {
  NavPredictTerms t;
  t.T = imu.dt_s;
  float half[3], dv_b[3];
  for (uint8_t i = 0; i < 3; ++i) {
    half[i] = 0.5f * (imu.dtheta_rad[i] - x.bg[i] * t.T);  // (5-2): omega = p_m - lambda_p
    dv_b[i] = imu.dvel_m_s[i] - x.ba[i] * t.T;             // (5-5): f = A_m - lambda_A
  }
  float e[4], qmid[4];
  quat_exp(half, e);
  quat_mul(x.q, e, qmid);
  nav_rotation_from_quaternion(qmid, t.Rmid);
  mul_r(t.Rmid, dv_b, t.dv_ned);
  float dv[3] = {t.dv_ned[0], t.dv_ned[1], t.dv_ned[2] + prm.gravity_m_s2 * t.T};  // (5-4): + R^T g in body = g in NED
  for (uint8_t i = 0; i < 3; ++i) {
    x.p[i] += (x.v[i] + 0.5f * dv[i]) * t.T;  // (6-30a..c) in NED: p_dot = v
    x.v[i] += dv[i];                          // (6-30d..f) in NED: v_dot = R f + g
  }
  quat_mul(qmid, e, x.q);  // (6-30j..l) as q_dot = q [omega] / 2
  quat_normalise(x.q);
  return t;
}

// Half of Qd (6-32): acc noise through -R on dv, gyro noise through -R on dtheta (T R diag(q)
// R^T / 2 each), the bias walks on their own states (T q / 2).
struct HalfNoise {
  float v[6];
  float theta[6];
  float ba[3];
  float bg[3];
};

static void half_noise(const NavParams& prm, const NavPredictTerms& t, HalfNoise& q) {
  const float h = 0.5f * t.T;
  rotated_diagonal(t.Rmid, prm.acc_noise_psd, h, q.v);
  rotated_diagonal(t.Rmid, prm.gyro_noise_psd, h, q.theta);
  for (uint8_t i = 0; i < 3; ++i) {
    q.ba[i] = h * prm.acc_bias_walk_psd[i];
    q.bg[i] = h * prm.gyro_bias_walk_psd[i];
  }
}

static void add_half_noise(float P[kNavPSize], const HalfNoise& q) {
  add_block(P, kNavDv, q.v);
  add_block(P, kNavDtheta, q.theta);
  for (uint8_t i = 0; i < 3; ++i) {
    P[nav_pidx(static_cast<uint8_t>(kNavDba + i), static_cast<uint8_t>(kNavDba + i))] += q.ba[i];
    P[nav_pidx(static_cast<uint8_t>(kNavDbg + i), static_cast<uint8_t>(kNavDbg + i))] += q.bg[i];
  }
}

void nav_predict_covariance(float P[kNavPSize], const NavParams& prm, const NavPredictTerms& t) {
  PeriodMaps m;
  period_maps(t, m);
  HalfNoise q;
  half_noise(prm, t, q);
  // Half of Qd before the velocity and attitude maps and half after them: the maps then make
  // the cross terms of Van Loan's Qd to its leading order (dp-dv T^2/2, dv-dba and dtheta-dbg
  // -R T^2/2, docs/onboard.md).
  block_map(P, m.pos);
  add_half_noise(P, q);
  block_map(P, m.vel);
  block_map(P, m.att);
  add_half_noise(P, q);
  block_map(P, m.pos);
}

void nav_transition_apply(const NavPredictTerms& t, float dx[kNavStates]) {
  PeriodMaps m;
  period_maps(t, m);
  block_map_vector(dx, m.pos);
  block_map_vector(dx, m.vel);
  block_map_vector(dx, m.att);
  block_map_vector(dx, m.pos);
}

void nav_predict(NavState& s, const NavParams& prm, const NavImu& imu) {
  nav_inject(s);
  if (!(imu.dt_s > 0.0f)) return;
  const NavPredictTerms t = nav_predict_nominal(s.x, prm, imu);
  nav_rotation_from_quaternion(s.x.q, s.R);
  nav_predict_covariance(s.P, prm, t);
}

NavUpdate nav_scalar_update(NavState& s, const NavRow& H, float y0, float r, float gate_nis) {
  float y = y0;
  for (uint8_t k = 0; k < H.n; ++k) y -= H.val[k] * s.dx[H.idx[k]];
  float c[kNavStates], col[kNavStates];  // c = P h^T
  for (uint8_t k = 0; k < H.n; ++k) {
    column(s.P, H.idx[k], col);
    const float h = H.val[k];
    for (uint8_t i = 0; i < kNavStates; ++i) c[i] = (k == 0) ? h * col[i] : c[i] + h * col[i];
  }
  float S = r;
  for (uint8_t k = 0; k < H.n; ++k) S += H.val[k] * c[H.idx[k]];
  if (!(S > 0.0f) || !finite(S) || !finite(y)) return NavUpdate::invalid;
  const float inv = 1.0f / S;
  const float nis = y * y * inv;
  s.last_nis = nis;
  if (gate_nis > 0.0f && nis > gate_nis) return NavUpdate::rejected;
  float k[kNavStates];
  const float ky = y * inv;
  for (uint8_t i = 0; i < kNavStates; ++i) {
    k[i] = c[i] * inv;
    s.dx[i] += c[i] * ky;  // dx += k y
  }
  // P - k c^T (= P - c c^T / S, the Joseph form's value for the optimal gain; symmetric because
  // only the upper triangle exists).
  uint8_t n = 0;
  for (uint8_t i = 0; i < kNavStates; ++i) {
    const float ki = k[i];
    for (uint8_t j = i; j < kNavStates; ++j) s.P[n++] -= ki * c[j];
  }
  return NavUpdate::accepted;
}

void nav_mag_model(const float R[9], const NavParams& prm, float b[3], float H[9]) {
  const float* m = prm.mag_ned;
  mul_rt(R, m, b);  // (6-27d..f): h = R^T m
  // H = R^T [m x]: column j of [m x] is e_j x ... written out; row i of R^T is column i of R.
  const float mx[9] = {0.0f, -m[2], m[1], m[2], 0.0f, -m[0], -m[1], m[0], 0.0f};
  for (uint8_t i = 0; i < 3; ++i) {
    for (uint8_t j = 0; j < 3; ++j) {
      H[3 * i + j] = R[i] * mx[j] + R[3 + i] * mx[3 + j] + R[6 + i] * mx[6 + j];
    }
  }
}

NavUpdate nav_update_mag(NavState& s, const NavParams& prm, const float mag_body[3], uint8_t count, float age_s,
                         const float* dtheta_rad) {
  const float n2 = mag_body[0] * mag_body[0] + mag_body[1] * mag_body[1] + mag_body[2] * mag_body[2];
  if (!(n2 > 0.0f) || !finite(n2)) {
    ++s.mag.invalid;
    return NavUpdate::invalid;
  }
  const float inv_norm = nav_rsqrt(n2);  // (5-3-3): the unit field
  float b[3], H[9], y[3], var[3];
  nav_mag_model(s.R, prm, b, H);
  // The mean reading is age_s old: the field then, and its dependence on the gyro bias through
  // the rotation since (without it the averaged readings' consistency suffers: docs/onboard.md).
  const float zero3[3] = {0.0f, 0.0f, 0.0f};
  float b_then[3], Hg[9];
  nav_mag_referred(b, dtheta_rad != nullptr ? dtheta_rad : zero3, s.x.bg, age_s, b_then, Hg);
  const float n_inv = 1.0f / static_cast<float>(count == 0 ? 1 : count);
  // The attitude's random walk between the readings and the step's end, which the rate does not
  // predict: the mean of a walk over a window W seen from its end has variance q W / 3 = q 2 age / 3
  // (gyro noise density q, its mean over the axes as R diag(q) R^T is nearly isotropic).
  const float walk = (2.0f / 3.0f) * age_s * (1.0f / 3.0f) *
                     (prm.gyro_noise_psd[0] + prm.gyro_noise_psd[1] + prm.gyro_noise_psd[2]);
  for (uint8_t i = 0; i < 3; ++i) {
    y[i] = mag_body[i] * inv_norm - b_then[i];
    const float h2 = H[3 * i] * H[3 * i] + H[3 * i + 1] * H[3 * i + 1] + H[3 * i + 2] * H[3 * i + 2];
    var[i] = prm.mag_var[i] * n_inv + walk * h2;  // R of the mean of `count` readings, plus the walk
  }
  if (prm.mag_gate_nis > 0.0f) {
    // The 3-dof NIS of the whole field (what the three scalar NIS sum to): S = H P_tt H^T + R on
    // the attitude block, y against the pending error; LDL^T of the 3 x 3.
    float e[3], HP[9], S[9];
    for (uint8_t i = 0; i < 3; ++i) {
      e[i] = y[i];
      for (uint8_t j = 0; j < 3; ++j) e[i] -= H[3 * i + j] * s.dx[kNavDtheta + j];
      for (uint8_t j = 0; j < 3; ++j) {
        float acc = 0.0f;
        for (uint8_t k = 0; k < 3; ++k) {
          acc += H[3 * i + k] * s.P[nav_pidx(static_cast<uint8_t>(kNavDtheta + k), static_cast<uint8_t>(kNavDtheta + j))];
        }
        HP[3 * i + j] = acc;
      }
    }
    for (uint8_t i = 0; i < 3; ++i) {
      for (uint8_t j = i; j < 3; ++j) {
        float acc = (i == j) ? var[i] : 0.0f;
        for (uint8_t k = 0; k < 3; ++k) acc += HP[3 * i + k] * H[3 * j + k];
        S[3 * i + j] = acc;
        S[3 * j + i] = acc;
      }
    }
    const float d0 = S[0];
    const float l10 = S[3] / d0, l20 = S[6] / d0;
    const float d1 = S[4] - l10 * S[3];
    const float l21 = (S[7] - l20 * S[3]) / d1;
    const float d2 = S[8] - l20 * S[6] - l21 * l21 * d1;
    const float z0 = e[0], z1 = e[1] - l10 * z0, z2 = e[2] - l20 * z0 - l21 * z1;
    const float nis = z0 * z0 / d0 + z1 * z1 / d1 + z2 * z2 / d2;
    if (!(d0 > 0.0f && d1 > 0.0f && d2 > 0.0f) || !finite(nis)) {
      ++s.mag.invalid;
      return NavUpdate::invalid;
    }
    s.last_nis = nis;
    if (nis > prm.mag_gate_nis) {
      ++s.mag.rejected;
      return NavUpdate::rejected;
    }
  }
  // The three axes carry two scalars of information: b^T H = b^T R^T [m x] = m^T [m x] = 0, so
  // the combination of the innovations along R_m b (R_m = diag(var)) has no gain. In the
  // whitened innovation R_m^-1/2 y that direction is n = R_m^1/2 b; the two unit vectors e1, e2
  // normal to it give the scalar updates z_k = e_k^T R_m^-1/2 y, H_k = e_k^T R_m^-1/2 H, r = 1,
  // which are exactly the 3-D update (and the three sequential scalar updates of one
  // linearisation point; tested), for two thirds of the cost.
  float inv_sigma[3], n[3];
  for (uint8_t i = 0; i < 3; ++i) {
    inv_sigma[i] = rsqrt_steps(var[i], 2);  // 4.4e-6: the whitening's scale, not its directions
    n[i] = b[i] * var[i] * inv_sigma[i];  // sigma_i b_i
  }
  const float kn = rsqrt_steps(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 2);
  for (uint8_t i = 0; i < 3; ++i) n[i] *= kn;
  // e1 = n x (the axis where |n| is smallest), normalised; e2 = n x e1.
  uint8_t a = 0;
  for (uint8_t i = 1; i < 3; ++i) {
    if ((n[i] < 0.0f ? -n[i] : n[i]) < (n[a] < 0.0f ? -n[a] : n[a])) a = i;
  }
  const uint8_t a1 = static_cast<uint8_t>((a + 1) % 3), a2 = static_cast<uint8_t>((a + 2) % 3);
  float e[2][3];
  e[0][a] = 0.0f;  // n x e_a: component a is zero, a1 gets n_a2, a2 gets -n_a1
  e[0][a1] = n[a2];
  e[0][a2] = -n[a1];
  const float ke = rsqrt_steps(n[a1] * n[a1] + n[a2] * n[a2], 2);
  e[0][a1] *= ke;
  e[0][a2] *= ke;
  e[1][0] = n[1] * e[0][2] - n[2] * e[0][1];
  e[1][1] = n[2] * e[0][0] - n[0] * e[0][2];
  e[1][2] = n[0] * e[0][1] - n[1] * e[0][0];
  NavRow row;
  row.n = age_s > 0.0f ? 6 : 3;
  for (uint8_t j = 0; j < 3; ++j) {
    row.idx[j] = static_cast<uint8_t>(kNavDtheta + j);
    row.idx[3 + j] = static_cast<uint8_t>(kNavDbg + j);
  }
  float nis = 0.0f;
  for (uint8_t k = 0; k < 2; ++k) {
    float t[3];
    for (uint8_t i = 0; i < 3; ++i) t[i] = e[k][i] * inv_sigma[i];
    const float z = t[0] * y[0] + t[1] * y[1] + t[2] * y[2];
    for (uint8_t j = 0; j < 3; ++j) {
      row.val[j] = t[0] * H[j] + t[1] * H[3 + j] + t[2] * H[6 + j];
      row.val[3 + j] = t[0] * Hg[j] + t[1] * Hg[3 + j] + t[2] * Hg[6 + j];
    }
    if (nav_scalar_update(s, row, z, 1.0f, 0.0f) != NavUpdate::accepted) {
      ++s.mag.invalid;
      return NavUpdate::invalid;
    }
    nis += s.last_nis;
  }
  s.last_nis = nis;
  ++s.mag.accepted;
  return NavUpdate::accepted;
}

bool nav_ir_model(const NavNominal& x, const float R[9], const NavParams& prm, uint8_t sensor, float& h,
                  NavRow& H, float age_s) {
  const uint8_t axis = static_cast<uint8_t>(sensor / 2);
  const float sign = (sensor % 2 == 0) ? 1.0f : -1.0f;
  float d[3], o[3];
  for (uint8_t i = 0; i < 3; ++i) {
    d[i] = sign * R[3 * i + axis];                // d = R e_s
    o[i] = x.p[i] + prm.ir_offset_m[sensor] * d[i];  // o = p + R r_s (App. C mounting point)
  }
  // The wall the ray meets first (math::first_hit): per axis the plane it heads to.
  const float high[3] = {prm.room_m[0], prm.room_m[1], 0.0f};
  const float low[3] = {0.0f, 0.0f, -prm.room_m[2]};
  uint8_t k = 3;
  float t = 0.0f;
  for (uint8_t i = 0; i < 3; ++i) {
    if (d[i] == 0.0f) continue;
    const float ti = ((d[i] > 0.0f ? high[i] : low[i]) - o[i]) / d[i];
    if (k == 3 || ti < t) {
      k = i;
      t = ti;
    }
  }
  if (k == 3) return false;
  const float dk = d[k];
  if (!(dk >= 0.01f || dk <= -0.01f) || !(t > 0.0f) || !finite(t)) return false;
  const float inv = 1.0f / dk;
  // age_s > 0: the range age_s earlier, from p - v age: t + v_k age / d_k (the wall and the
  // attitude of now), so dt/ddv_k = age / d_k.
  if (age_s > 0.0f) t += x.v[k] * age_s * inv;
  h = t;  // (6-34d..i), exact ray: t = (c - o_k) / d_k
  // dt/ddp_k = -1/d_k; dt/ddtheta = row k of [w x] / d_k, w = R r_s + t R e_s = (offset + t) d.
  const float wk = (prm.ir_offset_m[sensor] + t) * inv;
  const float w[3] = {wk * d[0], wk * d[1], wk * d[2]};
  const uint8_t a1 = static_cast<uint8_t>((k + 1) % 3), a2 = static_cast<uint8_t>((k + 2) % 3);
  H.n = 3;
  H.idx[0] = k;
  H.val[0] = -inv;
  // Row k of [w x]: entry (k, a1) = -w_a2, entry (k, a2) = +w_a1.
  H.idx[1] = static_cast<uint8_t>(kNavDtheta + a1);
  H.val[1] = -w[a2];
  H.idx[2] = static_cast<uint8_t>(kNavDtheta + a2);
  H.val[2] = w[a1];
  if (age_s > 0.0f) {
    H.n = 4;
    H.idx[3] = static_cast<uint8_t>(kNavDv + k);
    H.val[3] = age_s * inv;
  }
  return true;
}

void nav_mag_referred(const float b[3], const float dtheta_rad[3], const float bg[3], float age_s, float b_then[3],
                      float H_bg[9]) {
  float w[3];
  for (uint8_t i = 0; i < 3; ++i) w[i] = dtheta_rad[i] - bg[i] * age_s;  // (5-2) over the age
  b_then[0] = b[0] + (w[1] * b[2] - w[2] * b[1]);
  b_then[1] = b[1] + (w[2] * b[0] - w[0] * b[2]);
  b_then[2] = b[2] + (w[0] * b[1] - w[1] * b[0]);
  // w x b = -[b x] w, dw/dbg = -age I: d(w x b)/dbg = age [b x].
  H_bg[0] = 0.0f;
  H_bg[1] = -age_s * b[2];
  H_bg[2] = age_s * b[1];
  H_bg[3] = age_s * b[2];
  H_bg[4] = 0.0f;
  H_bg[5] = -age_s * b[0];
  H_bg[6] = -age_s * b[1];
  H_bg[7] = age_s * b[0];
  H_bg[8] = 0.0f;
}

NavUpdate nav_update_ir(NavState& s, const NavParams& prm, uint8_t sensor, float range_m, uint8_t count, float age_s) {
  NavCounters& cnt = s.ir[sensor];
  float h;
  NavRow H;
  if (!finite(range_m) || !(range_m >= prm.ir_min_m && range_m <= prm.ir_max_m) ||
      !nav_ir_model(s.x, s.R, prm, sensor, h, H, age_s)) {
    ++cnt.invalid;
    return NavUpdate::invalid;
  }
  const float r = prm.ir_var_m2[sensor] / static_cast<float>(count == 0 ? 1 : count);
  const NavUpdate u = nav_scalar_update(s, H, range_m - h, r, prm.ir_gate_nis);
  if (u == NavUpdate::accepted) {
    ++cnt.accepted;
  } else if (u == NavUpdate::rejected) {
    ++cnt.rejected;
  } else {
    ++cnt.invalid;
  }
  return u;
}

void nav_inject(NavState& s) {
  bool any = false;
  for (uint8_t i = 0; i < kNavStates; ++i) any = any || s.dx[i] != 0.0f;
  if (!any) return;
  for (uint8_t i = 0; i < 3; ++i) {
    s.x.p[i] += s.dx[kNavDp + i];
    s.x.v[i] += s.dx[kNavDv + i];
    s.x.ba[i] += s.dx[kNavDba + i];
    s.x.bg[i] += s.dx[kNavDbg + i];
  }
  float e[4], q[4];
  quat_exp(&s.dx[kNavDtheta], e);
  quat_mul(e, s.x.q, q);  // R_true = Exp(dtheta) R
  for (uint8_t i = 0; i < 4; ++i) s.x.q[i] = q[i];
  quat_normalise(s.x.q);
  nav_rotation_from_quaternion(s.x.q, s.R);
  for (uint8_t i = 0; i < kNavStates; ++i) s.dx[i] = 0.0f;
}

void nav_step(NavState& s, const NavParams& prm, const NavImu& imu, const NavMeasurements& m) {
  nav_predict(s, prm, imu);
  if (m.mag_count != 0) nav_update_mag(s, prm, m.mag, m.mag_count, m.mag_age_s, m.mag_dtheta_rad);
  for (uint8_t i = 0; i < 6; ++i) {
    if (m.ir_count[i] != 0) nav_update_ir(s, prm, i, m.ir_m[i], m.ir_count[i], m.ir_age_s[i]);
  }
  nav_inject(s);
}

float nav_ir_range_from_counts(uint16_t counts, float a, float b) {
  if (counts == 0) return -1.0f;
  return a / static_cast<float>(counts) + b;  // (9-1) inverted, App. C
}

void nav_measurements_from_counts(const NavParams& prm, const NavAccumulator& acc, NavMeasurements& m) {
  const float slots = static_cast<float>(acc.slots);
  m.mag_count = acc.mag_n;
  if (acc.mag_n != 0) {
    const float inv = 1.0f / static_cast<float>(acc.mag_n);
    for (uint8_t i = 0; i < 3; ++i) m.mag[i] = static_cast<float>(acc.mag_counts[i]) * inv;
    // A reading pushed when `slots` slots had been summed is (slots_total - that) slots old.
    m.mag_age_s = (slots - static_cast<float>(acc.mag_slot_sum) * inv) * prm.slot_dt_s;
    // The gyro's integral from each reading to the end: the sum now minus the sum then, averaged.
    for (uint8_t i = 0; i < 3; ++i) {
      m.mag_dtheta_rad[i] = (static_cast<float>(acc.gyro_counts[i]) - static_cast<float>(acc.mag_gyro_sum[i]) * inv) *
                            (prm.gyro_rad_s_per_count[i] * prm.slot_dt_s);
    }
  }
  for (uint8_t s = 0; s < 6; ++s) {
    m.ir_count[s] = acc.ir_n[s];
    if (acc.ir_n[s] == 0) continue;
    const float inv = 1.0f / static_cast<float>(acc.ir_n[s]);
    m.ir_m[s] = prm.ir_curve_a[s] / (static_cast<float>(acc.ir_counts[s]) * inv) + prm.ir_curve_b[s];  // (9-1) inverted
    m.ir_age_s[s] = (slots - static_cast<float>(acc.ir_slot_sum[s]) * inv) * prm.slot_dt_s;
  }
}

}  // namespace onboard
}  // namespace quadnav
