#include "quadnav/vehicle/params.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace quadnav::vehicle {
namespace {

TEST(VehicleParams, DefaultsAreAppendixA1) {
  const VehicleParams p;
  EXPECT_EQ(p.gravity_m_s2, 9.806);
  EXPECT_EQ(p.air_density_kg_m3, 1.293);
  EXPECT_EQ(p.arm_length_m, 0.232);
  EXPECT_EQ(p.mass_kg, 0.53);
  EXPECT_EQ(p.rotor_height_m, 0.058);
  EXPECT_EQ(p.thrust_factor_N_s2, 3.13e-5);
  EXPECT_EQ(p.drag_factor_N_m_s2, 7.5e-7);
  EXPECT_EQ(p.inertia_xx_kg_m2, 6.228e-3);
  EXPECT_EQ(p.inertia_yy_kg_m2, 6.228e-3);
  EXPECT_EQ(p.inertia_zz_kg_m2, 1.121e-2);
  EXPECT_EQ(p.gear_ratio, 4.0);
  EXPECT_EQ(p.rotor_inertia_kg_m2, 6.01e-5);
  EXPECT_EQ(p.blade_count, 2);
  EXPECT_EQ(p.rotor_radius_m, 0.15);
  EXPECT_EQ(p.blade_chord_m, 0.0394);
  EXPECT_EQ(p.blade_pitch_rad, 0.2618);
  EXPECT_EQ(p.blade_twist_rad, 0.045);
  EXPECT_EQ(p.lift_slope_per_rad, 5.7);
  EXPECT_EQ(p.blade_drag_coefficient, 0.052);
  EXPECT_EQ(p.hub_area_m2, 0.005);
  EXPECT_EQ(p.drag_coefficient_x, 1.32);
  EXPECT_EQ(p.drag_coefficient_y, 1.32);
  EXPECT_EQ(p.drag_coefficient_z, 1.32);
  EXPECT_EQ(p.volume_m3, 3.04e-4);
  EXPECT_EQ(p.speed_slope_a_omega, 2.7542);
  EXPECT_EQ(p.speed_shift_b_omega, 3.627);
  EXPECT_EQ(p.fidelity, ModelFidelity::kComplete);
  EXPECT_FALSE(p.ground_effect);
}

TEST(VehicleParams, DerivedQuantitiesMatchAppendixA1) {
  const VehicleParams p;
  EXPECT_NEAR(p.solidity(), 0.1672, 5e-5);  // A-1's rounding of 2 * 0.0394 / (pi 0.15)
  EXPECT_NEAR(p.disk_area_m2(), 0.0707, 5e-5);
  EXPECT_NEAR(p.weight_per_rotor_N(), 1.2993, 5e-5);
  EXPECT_NEAR(p.hover_rotor_speed_rad_s(), 203.7425, 5e-4);
  // Momentum theory in hover: T = 2 rho A v_i^2.
  const double vi = p.hover_induced_velocity_m_s();
  EXPECT_NEAR(2.0 * p.air_density_kg_m3 * p.disk_area_m2() * vi * vi, p.weight_per_rotor_N(),
              1e-12);
}

TEST(VehicleParams, MotorTimeConstantIsInTheBriefsRange) {
  const VehicleParams p;
  const double jt = p.motor_inertia_kg_m2 + p.rotor_inertia_kg_m2 / 16.0;
  EXPECT_DOUBLE_EQ(p.motor_total_inertia_kg_m2(), jt);
  const double tau = p.motor_time_constant_s();
  EXPECT_NEAR(tau, 0.67 * jt / (4.3e-3 * 4.3e-3), 1e-15);  // (3-39)
  EXPECT_GT(tau, 0.1);
  EXPECT_LT(tau, 0.2);
}

TEST(VehicleParams, DefaultsValidate) { EXPECT_NO_THROW(VehicleParams{}.validate()); }

struct BadCase {
  std::string field;
  std::function<void(VehicleParams&)> spoil;
};

TEST(VehicleParams, ValidateRejectsBadFieldsByName) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::vector<BadCase> cases = {
      {"mass_kg", [](VehicleParams& p) { p.mass_kg = -0.53; }},
      {"mass_kg", [](VehicleParams& p) { p.mass_kg = 0.0; }},
      {"air_density_kg_m3", [&](VehicleParams& p) { p.air_density_kg_m3 = kNaN; }},
      {"thrust_factor_N_s2", [&](VehicleParams& p) { p.thrust_factor_N_s2 = kInf; }},
      {"drag_factor_N_m_s2", [](VehicleParams& p) { p.drag_factor_N_m_s2 = -1e-7; }},
      {"rotor_radius_m", [](VehicleParams& p) { p.rotor_radius_m = 0.0; }},
      {"rotor_height_m", [&](VehicleParams& p) { p.rotor_height_m = kNaN; }},
      {"gravity_m_s2", [](VehicleParams& p) { p.gravity_m_s2 = -9.8; }},
      {"inertia_xx_kg_m2", [](VehicleParams& p) { p.inertia_xx_kg_m2 = -1.0; }},
      {"inertia_zz_kg_m2", [](VehicleParams& p) { p.inertia_zz_kg_m2 = 0.02; }},  // > Ixx + Iyy
      {"blade_count", [](VehicleParams& p) { p.blade_count = 0; }},
      {"gear_ratio", [](VehicleParams& p) { p.gear_ratio = 0.0; }},
      {"blade_pitch_rad", [&](VehicleParams& p) { p.blade_pitch_rad = kInf; }},
      {"drag_area_x_m2", [](VehicleParams& p) { p.drag_area_x_m2 = -0.005; }},
      {"drag_coefficient_z", [&](VehicleParams& p) { p.drag_coefficient_z = kNaN; }},
      {"motor_torque_constant_N_m_A", [](VehicleParams& p) { p.motor_torque_constant_N_m_A = 0.0; }},
      {"motor_resistance_ohm", [](VehicleParams& p) { p.motor_resistance_ohm = -0.67; }},
      {"motor_efficiency", [](VehicleParams& p) { p.motor_efficiency = 1.5; }},
      {"motor_voltage_max_V", [](VehicleParams& p) { p.motor_voltage_max_V = 0.0; }},
      {"motor_inertia_kg_m2",
       [](VehicleParams& p) { p.motor_inertia_kg_m2 = 0.0; p.rotor_inertia_kg_m2 = 0.0; }},
      {"rotor_fade_speed_rad_s", [](VehicleParams& p) { p.rotor_fade_speed_rad_s = 0.0; }},
      {"ground_effect_min_height_ratio",
       [](VehicleParams& p) { p.ground_effect_min_height_ratio = -1.0; }},
  };
  for (const BadCase& c : cases) {
    VehicleParams p;
    c.spoil(p);
    try {
      p.validate();
      ADD_FAILURE() << "validate() accepted a bad " << c.field;
    } catch (const std::invalid_argument& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("VehicleParams." + c.field), std::string::npos)
          << "message '" << message << "' does not name " << c.field;
    }
  }
}

}  // namespace
}  // namespace quadnav::vehicle
