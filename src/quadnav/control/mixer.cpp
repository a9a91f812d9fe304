#include "quadnav/control/mixer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "quadnav/math/rotor_map.hpp"

namespace quadnav::control {

void validate(const MixerParams& p) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(what);
  };
  require(std::isfinite(p.thrust_factor_N_s2) && p.thrust_factor_N_s2 > 0.0,
          "mixer.thrust_factor_N_s2 (b) must be finite and > 0");
  require(std::isfinite(p.drag_factor_N_m_s2) && p.drag_factor_N_m_s2 > 0.0,
          "mixer.drag_factor_N_m_s2 (d) must be finite and > 0");
  require(std::isfinite(p.rotor_speed_min_rad_s) && p.rotor_speed_min_rad_s >= 0.0,
          "mixer.rotor_speed_min_rad_s must be finite and >= 0");
  require(std::isfinite(p.rotor_speed_max_rad_s) &&
              p.rotor_speed_max_rad_s > p.rotor_speed_min_rad_s,
          "mixer.rotor_speed_max_rad_s must be finite and > rotor_speed_min_rad_s");
}

Mixer::Mixer(const MixerParams& params) : params_(params) { validate(params_); }

double Mixer::max_thrust_N() const {
  const double w = params_.rotor_speed_max_rad_s;
  return 4.0 * params_.thrust_factor_N_s2 * w * w;
}

Eigen::Vector4d Mixer::inputs_from_rotor_speeds(const Eigen::Vector4d& rotor_speed_rad_s) const {
  const double b = params_.thrust_factor_N_s2;
  const double d = params_.drag_factor_N_m_s2;
  const Eigen::Vector4d s = rotor_speed_rad_s.cwiseProduct(rotor_speed_rad_s);
  Eigen::Vector4d U;
  U(kU1) = b * (s(0) + s(1) + s(2) + s(3));   // (3-37)
  U(kU2) = b * (-s(1) + s(3));                // (3-37) corrected: l(-T2 + T4) of (3-19)
  U(kU3) = b * (s(0) - s(2));                 // (3-37)
  U(kU4) = d * (-s(0) + s(1) - s(2) + s(3));  // (3-37)
  return U;
}

Eigen::Vector4d Mixer::rotor_speeds_squared_from_inputs(const Eigen::Vector4d& U) const {
  return math::rotor_speeds_squared_from_inputs(params_.thrust_factor_N_s2, params_.drag_factor_N_m_s2, U);  // (3-44)
}

MixerResult Mixer::mix(const Eigen::Vector4d& U) const {
  const double b = params_.thrust_factor_N_s2;
  const double d = params_.drag_factor_N_m_s2;
  const double s_min = params_.rotor_speed_min_rad_s * params_.rotor_speed_min_rad_s;
  const double s_max = params_.rotor_speed_max_rad_s * params_.rotor_speed_max_rad_s;
  const double span = s_max - s_min;

  if (!U.allFinite()) throw std::invalid_argument("Mixer::mix: U is not finite");
  MixerResult out;
  const Eigen::Vector4d s_free = rotor_speeds_squared_from_inputs(U);
  for (int i = 0; i < 4; ++i) out.saturated[i] = s_free(i) < s_min || s_free(i) > s_max;

  // Omega_i^2 = c + a_i + y_i, (3-44) column by column: collective c, roll/pitch part
  // a = [P, -R, -P, R] and yaw part y = [-Y, Y, -Y, Y]. Motors 1, 3 (group A) carry pitch,
  // motors 2, 4 (group B) roll; yaw moves group A by -Y and group B by +Y.
  const double c0 = U(kU1) / (4.0 * b);
  const double roll = U(kU2) / (2.0 * b);
  const double pitch = U(kU3) / (2.0 * b);
  const double yaw = U(kU4) / (4.0 * d);

  // 1. Roll/pitch first. Within a group the rotors differ by 2|P| (or 2|R|), which neither
  //    collective nor yaw can change: if that exceeds the range, scale U2 and U3 by one
  //    factor so that the direction of the tilt moment is kept.
  const double largest = std::max(std::abs(roll), std::abs(pitch));
  const double alpha = 2.0 * largest > span ? span / (2.0 * largest) : 1.0;
  const Eigen::Vector4d a = alpha * Eigen::Vector4d(pitch, -roll, -pitch, roll);

  // With yaw part e, motors 1, 3 get u + a_i and motors 2, 4 get w + a_i, u = c - e and
  // w = c + e; the limits read u in [u_lo, u_hi], w in [w_lo, w_hi].
  const double u_lo = s_min - std::min(a(0), a(2));
  const double u_hi = s_max - std::max(a(0), a(2));
  const double w_lo = s_min - std::min(a(1), a(3));
  const double w_hi = s_max - std::max(a(1), a(3));
  // The delivered yaw part e (rotor-speed-squared units) keeps the sign of the demand and
  // never exceeds it: e in [e_lo, e_hi].
  const double e_lo = std::min(0.0, yaw);
  const double e_hi = std::max(0.0, yaw);

  // 2. Thrust next: the collective closest to the demand for which some admissible yaw
  //    part fits (c - e in [u_lo, u_hi], c + e in [w_lo, w_hi], e in [e_lo, e_hi]).
  //    c = (s_min + s_max) / 2 with e = 0 always fits, so the interval is not empty.
  const double c_min = std::max({0.5 * (u_lo + w_lo), w_lo - e_hi, u_lo + e_lo});
  const double c_max = std::min({0.5 * (u_hi + w_hi), u_hi + e_hi, w_hi - e_lo});
  const double c = std::max(c_min, std::min(c0, c_max));  // not std::clamp: rounding

  // 3. Yaw last: the yaw part closest to the demand at that collective.
  const double e_min = std::max({c - u_hi, w_lo - c, e_lo});
  const double e_max = std::min({c - u_lo, w_hi - c, e_hi});
  const double e = std::max(e_min, std::min(yaw, e_max));

  const Eigen::Vector4d s_cmd(c + a(0) - e, c + a(1) + e, c + a(2) - e, c + a(3) + e);
  for (int i = 0; i < 4; ++i) {
    out.rotor_speed_cmd_rad_s(i) = std::sqrt(std::clamp(s_cmd(i), s_min, s_max));  // rounding
  }
  out.U_achieved = inputs_from_rotor_speeds(out.rotor_speed_cmd_rad_s);

  // Direction of each cut, relative to the input's full scale so that rounding is not a cut.
  const Eigen::Vector4d scale(4.0 * b * s_max, b * s_max, b * s_max, 4.0 * d * s_max);
  for (int j = 0; j < 4; ++j) {
    const double shortfall = U(j) - out.U_achieved(j);
    const double tol = 1e-9 * scale(j);
    out.input_saturation[j] = shortfall > tol    ? Saturation::kUpper
                              : shortfall < -tol ? Saturation::kLower
                                                 : Saturation::kNone;
  }
  return out;
}

}  // namespace quadnav::control
