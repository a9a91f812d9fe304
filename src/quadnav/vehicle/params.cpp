#include "quadnav/vehicle/params.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace quadnav::vehicle {
namespace {

enum class Bound { kAny, kNonNegative, kPositive };

[[noreturn]] void fail(std::string_view field, std::string_view rule, double value) {
  std::ostringstream s;
  s << "VehicleParams." << field << " " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

void check(std::string_view field, double value, Bound bound) {
  if (!std::isfinite(value)) fail(field, "must be finite", value);
  if (bound == Bound::kNonNegative && value < 0.0) fail(field, "must be >= 0", value);
  if (bound == Bound::kPositive && !(value > 0.0)) fail(field, "must be > 0", value);
}

}  // namespace

void VehicleParams::validate() const {
  check("gravity_m_s2", gravity_m_s2, Bound::kNonNegative);  // 0 allowed for test set-ups
  check("air_density_kg_m3", air_density_kg_m3, Bound::kPositive);
  check("air_viscosity_Pa_s", air_viscosity_Pa_s, Bound::kNonNegative);
  check("arm_length_m", arm_length_m, Bound::kPositive);
  check("mass_kg", mass_kg, Bound::kPositive);
  check("rotor_height_m", rotor_height_m, Bound::kAny);  // < 0: rotors below the CoG
  check("volume_m3", volume_m3, Bound::kNonNegative);
  check("inertia_xx_kg_m2", inertia_xx_kg_m2, Bound::kPositive);
  check("inertia_yy_kg_m2", inertia_yy_kg_m2, Bound::kPositive);
  check("inertia_zz_kg_m2", inertia_zz_kg_m2, Bound::kPositive);
  // A rigid body's principal moments obey the triangle inequality.
  const double ixx = inertia_xx_kg_m2, iyy = inertia_yy_kg_m2, izz = inertia_zz_kg_m2;
  if (ixx > iyy + izz) fail("inertia_xx_kg_m2", "must be <= I_yy + I_zz", ixx);
  if (iyy > ixx + izz) fail("inertia_yy_kg_m2", "must be <= I_xx + I_zz", iyy);
  if (izz > ixx + iyy) fail("inertia_zz_kg_m2", "must be <= I_xx + I_yy", izz);

  check("thrust_factor_N_s2", thrust_factor_N_s2, Bound::kPositive);
  check("drag_factor_N_m_s2", drag_factor_N_m_s2, Bound::kPositive);
  check("gear_ratio", gear_ratio, Bound::kPositive);
  check("rotor_inertia_kg_m2", rotor_inertia_kg_m2, Bound::kNonNegative);
  if (blade_count < 1) fail("blade_count", "must be >= 1", static_cast<double>(blade_count));
  check("rotor_radius_m", rotor_radius_m, Bound::kPositive);
  check("blade_chord_m", blade_chord_m, Bound::kPositive);
  check("blade_pitch_rad", blade_pitch_rad, Bound::kAny);
  check("blade_twist_rad", blade_twist_rad, Bound::kAny);
  check("lift_slope_per_rad", lift_slope_per_rad, Bound::kPositive);
  check("blade_drag_coefficient", blade_drag_coefficient, Bound::kNonNegative);
  check("hub_area_m2", hub_area_m2, Bound::kNonNegative);
  check("speed_slope_a_omega", speed_slope_a_omega, Bound::kAny);
  check("speed_shift_b_omega", speed_shift_b_omega, Bound::kAny);

  check("drag_coefficient_x", drag_coefficient_x, Bound::kNonNegative);
  check("drag_coefficient_y", drag_coefficient_y, Bound::kNonNegative);
  check("drag_coefficient_z", drag_coefficient_z, Bound::kNonNegative);
  check("drag_area_x_m2", drag_area_x_m2, Bound::kNonNegative);
  check("drag_area_y_m2", drag_area_y_m2, Bound::kNonNegative);
  check("drag_area_z_m2", drag_area_z_m2, Bound::kNonNegative);

  check("motor_torque_constant_N_m_A", motor_torque_constant_N_m_A, Bound::kPositive);
  check("motor_resistance_ohm", motor_resistance_ohm, Bound::kPositive);
  check("motor_inertia_kg_m2", motor_inertia_kg_m2, Bound::kNonNegative);
  if (!(motor_total_inertia_kg_m2() > 0.0)) {
    fail("motor_inertia_kg_m2", "and rotor_inertia_kg_m2 must not both be 0",
         motor_inertia_kg_m2);
  }
  check("motor_efficiency", motor_efficiency, Bound::kPositive);
  if (motor_efficiency > 1.0) fail("motor_efficiency", "must be <= 1", motor_efficiency);
  check("motor_voltage_max_V", motor_voltage_max_V, Bound::kPositive);

  check("ground_effect_min_height_ratio", ground_effect_min_height_ratio, Bound::kPositive);
  check("rotor_fade_speed_rad_s", rotor_fade_speed_rad_s, Bound::kPositive);
  if (fidelity != ModelFidelity::kComplete && fidelity != ModelFidelity::kSimplified) {
    fail("fidelity", "is not a ModelFidelity", static_cast<double>(static_cast<int>(fidelity)));
  }
  if (inflow != InflowModel::kNominalThrust && inflow != InflowModel::kHoverWeight) {
    fail("inflow", "is not an InflowModel", static_cast<double>(static_cast<int>(inflow)));
  }
}

}  // namespace quadnav::vehicle
