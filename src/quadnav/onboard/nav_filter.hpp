// The full 15-state navigation filter of the thesis (6-4, (6-29)...(6-35)) for the ATmega2560
// (issue 16 item 2), in its error-state form (estimation/nav_mekf_model.hpp, docs/onboard.md
// "Navigation filter"): the nominal position, NED velocity, accelerometer bias, attitude
// quaternion and gyro bias, and the covariance of their 15-state error
//   [dp (NED) | dv (NED) | dlambda_A (body) | dtheta (earth frame) | dlambda_g (body)],
// p_true = p + dp, v_true = v + dv, R_true = Exp(dtheta) R, lambda_true = lambda + dlambda.
//
// Single-precision float (soft float on the AVR; float, never double, on the host so that both
// builds compute the same thing). Freestanding like the rest of the module: <stdint.h> only, no
// heap, no exceptions, caller-owned structs, no static data. The 381-Hz slot stays integer and
// only sums the IMU counts (nav_accumulator.hpp); this filter runs in the navigation step.
//
// A navigation step: nav_predict() with the increments summed since the last step, then the
// magnetometer (6-27d..f, its three axes as the two scalar updates they amount to) and each IR
// range (6-34d..i, the exact
// ray) as sequential scalar updates, then nav_inject() (nav_step() does all of it). Updates between
// two injections share the nominal as their linearisation point; each innovation is taken against
// the nominal corrected to first order by the error already estimated (y = z - h - H dx).
#ifndef QUADNAV_ONBOARD_NAV_FILTER_HPP
#define QUADNAV_ONBOARD_NAV_FILTER_HPP

#include <stdint.h>

#include "quadnav/onboard/nav_accumulator.hpp"

namespace quadnav {
namespace onboard {

// Error-state indices (the slots of estimation::NavIndex).
enum NavIndex : uint8_t {
  kNavDp = 0,       // dp x, y, z (NED) [m]
  kNavDv = 3,       // dv x, y, z (NED) [m/s]
  kNavDba = 6,      // accelerometer bias error (body) [m/s^2]
  kNavDtheta = 9,   // attitude error (earth frame) [rad]
  kNavDbg = 12,     // gyro bias error (body) [rad/s]
  kNavStates = 15,
};
// P is symmetric: its upper triangle, row by row (P(i, j), i <= j, at nav_pidx(i, j)).
constexpr uint8_t kNavPSize = 120;

constexpr uint8_t nav_pidx(uint8_t i, uint8_t j) {
  return i <= j ? static_cast<uint8_t>(i * (29 - i) / 2 + j) : static_cast<uint8_t>(j * (29 - j) / 2 + i);
}

// World, sensors and tuning (const). Defaults: the thesis (App., C, H-1), as
// estimation::FullSetup and FullTuning; the noise densities are H-1's per-sample variances times
// their 0.01-s sample period (docs/estimation.md, "Q and R defaults").
struct NavParams {
  float gravity_m_s2{9.806f};                   // App. A-1
  float room_m[3]{4.0f, 4.0f, 4.0f};            // App. A-2: x, y, z size; floor z = 0, ceiling z = -z
  float mag_ned[3]{0.5f, 0.8660254f, 0.0f};     // unit field, App. A-2 (declination 60, inclination 0)
  float ir_offset_m[6]{0.04f, 0.04f, 0.04f, 0.04f, 0.01f, 0.01f};  // App. C, along each sensor's axis
  float gyro_noise_psd[3]{5e-5f, 2e-5f, 3e-5f};        // H-1 Q(1:3) x 0.01 s [(rad/s)^2 s]
  float gyro_bias_walk_psd[3]{8e-4f, 8e-4f, 3e-4f};    // H-1 Q(4:6) x 0.01 s [(rad/s^2)^2 s]
  float acc_noise_psd[3]{0.02f, 0.02f, 0.01f};         // H-1 Q(7:9) x 0.01 s [(m/s^2)^2 s]
  float acc_bias_walk_psd[3]{0.01f, 0.01f, 0.01f};     // H-1 Q(10:12) x 0.01 s [(m/s^3)^2 s]
  float mag_var[3]{3e-5f, 5e-5f, 6e-6f};               // H-1 R(1:3), unit field
  float ir_var_m2[6]{0.01f, 0.01f, 0.01f, 0.01f, 0.01f, 0.01f};  // H-1 R(4:9)
  // Gates (0: off, the thesis profile): the magnetometer's 3-dof NIS and an IR range's 1-dof NIS
  // above these are rejected (chi2inv(0.999, 3) = 16.27, chi2inv(0.999, 1) = 10.83 in the robust
  // profile). IR plausibility: ranges outside [ir_min_m, ir_max_m] are not applied.
  float mag_gate_nis{0.0f};
  float ir_gate_nis{0.0f};
  float ir_min_m{0.0f};
  float ir_max_m{1e30f};
  // Counts to SI (nav_imu_from_counts): App. C scales, the slot period of Table 8-1.
  float gyro_rad_s_per_count[3]{0.027497529f, 0.028755997f, 0.018055130f};  // 720 pi / (457, 437, 696 * 180)
  float acc_m_s2_per_count{0.098065f};                                // 9.8065 / 100
  float slot_dt_s{2620.8e-6f};
  float ir_curve_a[6]{905.65f, 905.65f, 905.65f, 905.65f, 905.65f, 905.65f};  // App. C GP2Y0A700K0F
  float ir_curve_b[6]{-0.015f, -0.015f, -0.015f, -0.015f, -0.015f, -0.015f};  // d = a / counts + b
};

// The nominal state; R is R_ned_body of q (3-5), row-major, kept with q.
struct NavNominal {
  float p[3]{0.0f, 0.0f, 0.0f};   // position, room frame NED [m]
  float v[3]{0.0f, 0.0f, 0.0f};   // velocity, NED [m/s]
  float ba[3]{0.0f, 0.0f, 0.0f};  // accelerometer bias, body [m/s^2]
  float q[4]{1.0f, 0.0f, 0.0f, 0.0f};  // q_ned_body, w x y z
  float bg[3]{0.0f, 0.0f, 0.0f};  // gyro bias, body [rad/s]
};

enum class NavUpdate : uint8_t { accepted = 0, rejected, invalid };

struct NavCounters {
  uint16_t accepted{0};
  uint16_t rejected{0};
  uint16_t invalid{0};
};

struct NavState {
  NavNominal x;
  float R[9]{1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
  float dx[kNavStates]{};  // error estimated since the last injection
  float P[kNavPSize]{};
  NavCounters mag;
  NavCounters ir[6];
  float last_nis{0.0f};    // of the last update attempted
};

// IMU increments over one navigation period: the integrals of the gyro and accelerometer
// readings over dt_s (body FRD), biases not removed.
struct NavImu {
  float dtheta_rad[3]{0.0f, 0.0f, 0.0f};
  float dvel_m_s[3]{0.0f, 0.0f, 0.0f};
  float dt_s{0.0f};
};

// Measurements of one navigation step: per sensor the mean of the `count` readings since the
// last step (0: none) and their mean age before the step's end [s]. The update takes R / count
// and refers the prediction to the mean reading time to first order: the IR range moved by the
// velocity over the age; the body field turned by mag_dtheta_rad, the mean of the gyro's
// integral from each reading to the step's end (bias not removed: the update removes bg age).
struct NavMeasurements {
  float mag[3]{0.0f, 0.0f, 0.0f};  // any unit (normalised)
  float mag_dtheta_rad[3]{0.0f, 0.0f, 0.0f};
  float mag_age_s{0.0f};
  uint8_t mag_count{0};
  float ir_m[6]{0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};  // X1, X2, Y1, Y2, Z1, Z2
  float ir_age_s[6]{0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  uint8_t ir_count[6]{0, 0, 0, 0, 0, 0};
};

// A sparse measurement row: H's non-zero entries (at most six: the magnetometer's dtheta and
// dlambda_g, the IR ray's dp_k, two of dtheta and dv_k).
struct NavRow {
  uint8_t idx[6]{0, 0, 0, 0, 0, 0};
  float val[6]{0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  uint8_t n{0};
};

void nav_rotation_from_quaternion(const float q[4], float R[9]);
float nav_rsqrt(float x);  // 1/sqrt(x), x > 0 (bit estimate + 3 Newton steps, ~1e-7)

// Initialises from a nominal state and an error covariance (upper triangle); dx zero.
void nav_init(NavState& s, const NavNominal& x, const float P_upper[kNavPSize]);
// P = diag(sigma^2).
void nav_diagonal_covariance(const float sigma[kNavStates], float P_upper[kNavPSize]);

NavImu nav_imu_from_counts(const NavParams& prm, const NavAccumulator& acc);

// What the prediction of one period linearises about (for the covariance and for tests).
struct NavPredictTerms {
  float T{0.0f};       // period [s]
  float Rmid[9]{};     // R at mid-period
  float dv_ned[3]{};   // R_mid (dvel - ba T): the specific-force increment, NED
};

// Nominal state over one period (bias-corrected increments, mid-period attitude):
//   q <- q Exp(dtheta_b), v <- v + R_mid dv_b + g T, p <- p + v T + (R_mid dv_b + g T) T / 2.
NavPredictTerms nav_predict_nominal(NavNominal& x, const NavParams& prm, const NavImu& imu);
// P <- Phi P Phi^T + Qd through the six block maps of docs/onboard.md (upper triangle only).
void nav_predict_covariance(float P[kNavPSize], const NavParams& prm, const NavPredictTerms& t);
// The same block maps on an error vector: dx <- Phi dx (tests take Phi from it).
void nav_transition_apply(const NavPredictTerms& t, float dx[kNavStates]);
// Injects any pending error, then predicts the nominal and the covariance.
void nav_predict(NavState& s, const NavParams& prm, const NavImu& imu);

// The magnetometer model at the nominal: b = R^T m_ned (6-27d..f) and its Jacobian on dtheta,
// H = R^T [m_ned x] (3 x 3, row-major).
void nav_mag_model(const float R[9], const NavParams& prm, float b[3], float H[9]);
// The 3-D field (6-27d..f), normalised first, as the two scalar updates that carry all of its
// information (exactly the 3-D update, i.e. the three sequential scalar updates of one
// linearisation point; nav_filter.cpp), one gate on the 3-dof NIS; mag_body the mean of `count`
// readings of mean age age_s, dtheta_rad the mean gyro integral from them to now (null: none).
// last_nis: the NIS of the two scalars.
NavUpdate nav_update_mag(NavState& s, const NavParams& prm, const float mag_body[3], uint8_t count = 1,
                         float age_s = 0.0f, const float* dtheta_rad = nullptr);

// The exact IR ray of sensor s (0..5 = X1, X2, Y1, Y2, Z1, Z2) at the nominal: h the distance
// from the mounting point along the sensor's axis to the wall the ray meets first, H its three
// non-zero entries (dp_k, two of dtheta). False where undefined (|d_k| < 0.01 or t <= 0).
// age_s > 0: the range age_s earlier, h(p - v age), and H's fourth entry on dv_k.
bool nav_ir_model(const NavNominal& x, const float R[9], const NavParams& prm, uint8_t sensor, float& h,
                  NavRow& H, float age_s = 0.0f);
// The body field age_s earlier, b(t - age) = Exp(w) b ~ b + w x b with the rotation since
// w = dtheta - bg age (dtheta: the gyro's integral from then to now), and its Jacobian on
// dlambda_g, d(w x b)/d(lambda_g) = age [b x] (3 x 3, row-major).
void nav_mag_referred(const float b[3], const float dtheta_rad[3], const float bg[3], float age_s, float b_then[3],
                      float H_bg[9]);
// range_m the mean of `count` readings of mean age age_s.
NavUpdate nav_update_ir(NavState& s, const NavParams& prm, uint8_t sensor, float range_m, uint8_t count = 1,
                        float age_s = 0.0f);

// The generic sequential scalar update (P - k c^T with c = P h^T, k = c / s), on the pending
// error. y0 = z - h(nominal). gate_nis 0: no gate.
NavUpdate nav_scalar_update(NavState& s, const NavRow& H, float y0, float r, float gate_nis);

// Adds the pending error to the nominal (q <- Exp(dtheta) q) and zeroes it; P is kept.
void nav_inject(NavState& s);

// One navigation step: predict, magnetometer, the IR ranges present, inject.
void nav_step(NavState& s, const NavParams& prm, const NavImu& imu, const NavMeasurements& m);

// App. C IR curve inverted: d = a / counts + b (GP2Y0A700K0F: a = 905.65, b = -0.015);
// counts 0 (nothing seen) gives -1 (not a range).
float nav_ir_range_from_counts(uint16_t counts, float a, float b);

// The period's magnetometer and IR readings summed in the slot (nav_accumulator.hpp) as the
// measurements of a step: the mean magnetometer counts, the range of each sensor's mean counts
// (the curve applied to the mean: d is convex in counts, so this is the range of a harmonic-like
// mean, below the mean range by ~ d (sigma_c / c)^2, 5 mm at 2 m with the A-2 noise), the counts
// and their mean ages from the slot indices.
void nav_measurements_from_counts(const NavParams& prm, const NavAccumulator& acc, NavMeasurements& m);

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_NAV_FILTER_HPP
