#pragma once
// Parameters of the OS4-type quadrotor of the thesis (App. A-1) plus the DC-motor constants that
// the thesis does not give (our choice, see docs/model.md "Parameters"). A const model, apart from
// the mutable VehicleState (dynamics.hpp).

#include <cmath>
#include <numbers>

namespace quadnav::vehicle {

/// Which equations of motion the derivative uses.
enum class ModelFidelity {
  kComplete,    // blade-element rotors, hub forces, rolling moments, drag, gyro (3-6...3-21)
  kSimplified,  // T = b Omega^2, M_Q = d Omega^2, nothing else (3-29...3-37)
};

/// Induced velocity v_i used in the blade-element inflow ratio (docs/model.md, "Inflow").
enum class InflowModel {
  // Nomenclature v_i with W_prop replaced by the rotor's nominal thrust b Omega^2. Identical to the
  // thesis at Omega_H; keeps T ~ Omega^2 away from hover (no negative thrust at low speed).
  kNominalThrust,
  // Nomenclature v_i exactly as printed: the hover weight W_prop = m g / 4 at every rotor speed.
  // Thrust turns negative below ~117 rad/s and M_Q below ~100 rad/s (see docs/model.md).
  kHoverWeight,
};

struct VehicleParams {
  // --- Environment (App. A-1) ---
  double gravity_m_s2{9.806};       // g
  double air_density_kg_m3{1.293};  // rho
  double air_viscosity_Pa_s{1.8e-5};  // nu (listed in A-1, not used by the model)

  // --- Frame (App. A-1) ---
  double arm_length_m{0.232};       // l, CoG to rotor axis
  double mass_kg{0.53};             // m
  double rotor_height_m{0.058};     // h, rotor plane above the CoG (hubs at z_body = -h)
  double volume_m3{3.04e-4};        // Vol (listed in A-1; buoyancy rho Vol g = 0.004 N is ignored)
  double inertia_xx_kg_m2{6.228e-3};  // I_xx
  double inertia_yy_kg_m2{6.228e-3};  // I_yy
  double inertia_zz_kg_m2{1.121e-2};  // I_zz

  // --- Rotors (App. A-1) ---
  double thrust_factor_N_s2{3.13e-5};    // b, T = b Omega^2 (3-35)
  double drag_factor_N_m_s2{7.5e-7};     // d, M_Q = d Omega^2 (3-36)
  double gear_ratio{4.0};                // r, Omega_m = r Omega
  double rotor_inertia_kg_m2{6.01e-5};   // J_r, about the spin axis, rotor side
  int blade_count{2};                    // N
  double rotor_radius_m{0.15};           // R
  double blade_chord_m{0.0394};          // c
  double blade_pitch_rad{0.2618};        // theta_0, pitch of incidence
  double blade_twist_rad{0.045};         // theta_tw
  double lift_slope_per_rad{5.7};        // a
  double blade_drag_coefficient{0.052};  // C_d bar, section drag at 70 % radius
  double hub_area_m2{0.005};             // A_c, centre hub area
  double speed_slope_a_omega{2.7542};    // a_Omega of Omega = f(bin) (A-1; not used here)
  double speed_shift_b_omega{3.627};     // b_Omega of Omega = f(bin) (A-1; not used here)

  // --- Translational friction drag -1/2 C A rho u|u| (3-16...3-18) ---
  double drag_coefficient_x{1.32};  // C_x (C_u), App. A-1
  double drag_coefficient_y{1.32};  // C_y (C_v), App. A-1
  double drag_coefficient_z{1.32};  // C_z (C_w), App. A-1
  double drag_area_x_m2{0.005};     // A_u: our choice, = A_c (OS4 uses the hub area)
  double drag_area_y_m2{0.005};     // A_v: our choice, = A_c
  double drag_area_z_m2{0.005};     // A_w: our choice, = A_c

  // --- DC motor (3-38, 3-39): NOT in the thesis, our choice for the OS4 gear motor ---
  double motor_torque_constant_N_m_A{4.3e-3};  // k_m (= back-emf constant [V s/rad])
  double motor_resistance_ohm{0.67};           // R_m
  double motor_inertia_kg_m2{4.0e-7};          // J_m, armature
  double motor_efficiency{0.9};                // eta, gearbox + motor, in (0, 1]
  double motor_voltage_max_V{12.0};            // u_max; inputs are clamped to [0, u_max]

  // --- Model options ---
  ModelFidelity fidelity{ModelFidelity::kComplete};
  InflowModel inflow{InflowModel::kNominalThrust};
  bool ground_effect{false};                    // (3-22...3-27), needs the floor height
  double ground_effect_min_height_ratio{0.5};   // floor on z/R in (3-23), our choice
  double rotor_fade_speed_rad_s{10.0};          // below it rotor loads fade smoothly to 0

  /// Throws std::invalid_argument naming the first bad field ("VehicleParams.mass_kg ...").
  void validate() const;

  // --- Derived quantities ---
  /// sigma = N c / (pi R) (nomenclature); App. A-1 prints 0.1672.
  [[nodiscard]] double solidity() const {
    return static_cast<double>(blade_count) * blade_chord_m / (std::numbers::pi * rotor_radius_m);
  }
  /// A = pi R^2.
  [[nodiscard]] double disk_area_m2() const {
    return std::numbers::pi * rotor_radius_m * rotor_radius_m;
  }
  /// W_prop = m g / 4 (App. A-1: 1.2993 N).
  [[nodiscard]] double weight_per_rotor_N() const { return mass_kg * gravity_m_s2 / 4.0; }
  /// Omega_H = sqrt(W_prop / b) (App. A-1: 203.7425 rad/s).
  [[nodiscard]] double hover_rotor_speed_rad_s() const {
    return std::sqrt(weight_per_rotor_N() / thrust_factor_N_s2);
  }
  /// Hover induced velocity sqrt(W_prop / (2 rho A)) (nomenclature v_i at V = 0).
  [[nodiscard]] double hover_induced_velocity_m_s() const {
    return std::sqrt(weight_per_rotor_N() / (2.0 * air_density_kg_m3 * disk_area_m2()));
  }
  /// J_t = J_m + J_r / r^2: rotor and armature inertia referred to the motor shaft (our choice).
  [[nodiscard]] double motor_total_inertia_kg_m2() const {
    return motor_inertia_kg_m2 + rotor_inertia_kg_m2 / (gear_ratio * gear_ratio);
  }
  /// tau = R_m J_t / k_m^2 (3-39).
  [[nodiscard]] double motor_time_constant_s() const {
    return motor_resistance_ohm * motor_total_inertia_kg_m2() /
           (motor_torque_constant_N_m_A * motor_torque_constant_N_m_A);
  }
};

}  // namespace quadnav::vehicle
