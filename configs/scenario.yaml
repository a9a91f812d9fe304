# quadnav scenario template: every key, with its unit and its default.
#   quadnav simulate configs/scenario.yaml --out out/run
# This file IS the built-in default flight (`quadnav simulate --out DIR` with no file flies the
# same thing; a test checks that the two agree). Every key is optional except `duration_s` and
# `trajectory.waypoints`; a key that is not listed here is an error, so a typo never passes
# silently. Angles in files are in degrees (keys ending in _deg); everything else is SI.
# Frames (docs/conventions.md): room frame NED, x along the room's x wall, z DOWN, the floor is
# z = 0, so a height of 1.5 m is z_m: -1.5. Body frame forward-right-down.

name: default-flight          # free text, copied to summary.json
duration_s: 60.0              # [s] > 0, required
seed: 1                       # integer >= 0: the seed of every random stream (sensors)

rates:
  physics_hz: 1000.0          # [Hz] fixed RK4 step of the vehicle model
  controller_hz: 100.0        # [Hz] cascaded PID and mixer (App. A-1: dt = 0.01 s); <= physics_hz
  log_hz: 100.0               # [Hz] rows of truth.csv

room:                         # the box of (5-9): x in [0, x], y in [0, y], z in [-z, 0]
  x_room_m: 4.0               # [m] App. A-2
  y_room_m: 4.0               # [m] App. A-2
  z_room_m: 4.0               # [m] App. A-2
  psi_room_deg: 0.0           # [deg] heading of the room's x axis (5-6), App. A-2

vehicle:                      # OS4 parameters, App. A-1 (docs/model.md)
  model: complete             # complete (3-15..3-21) | simplified (3-29..3-37)
  inflow: nominal_thrust      # v_i of the blade-element inflow: nominal_thrust | hover_weight (docs/model.md)
  ground_effect: false        # (3-22..3-27), off as in the thesis
  gravity_m_s2: 9.806
  air_density_kg_m3: 1.293
  air_viscosity_Pa_s: 1.8e-5  # listed in A-1, not used by the model
  arm_length_m: 0.232         # l
  mass_kg: 0.53               # m, > 0
  rotor_height_m: 0.058       # h, rotor plane above the CoG
  volume_m3: 3.04e-4
  inertia_xx_kg_m2: 6.228e-3
  inertia_yy_kg_m2: 6.228e-3
  inertia_zz_kg_m2: 1.121e-2
  thrust_factor_N_s2: 3.13e-5   # b (3-35)
  drag_factor_N_m_s2: 7.5e-7    # d (3-36)
  gear_ratio: 4.0               # r
  rotor_inertia_kg_m2: 6.01e-5  # J_r
  blade_count: 2                # N
  rotor_radius_m: 0.15          # R
  blade_chord_m: 0.0394         # c
  blade_pitch_rad: 0.2618       # theta_0
  blade_twist_rad: 0.045        # theta_tw
  lift_slope_per_rad: 5.7       # a
  blade_drag_coefficient: 0.052 # C_d
  hub_area_m2: 0.005            # A_c
  speed_slope_a_omega: 2.7542   # a_Omega (listed in A-1, unused)
  speed_shift_b_omega: 3.627    # b_Omega (listed in A-1, unused)
  drag_coefficient_x: 1.32      # C_x, friction drag -1/2 C A rho u|u|
  drag_coefficient_y: 1.32
  drag_coefficient_z: 1.32
  drag_area_x_m2: 0.005         # A_u (our choice, = A_c)
  drag_area_y_m2: 0.005
  drag_area_z_m2: 0.005
  motor_torque_constant_N_m_A: 4.3e-3   # k_m (3-38) -- not in the thesis, our choice
  motor_resistance_ohm: 0.67            # R_m (3-39) -- our choice
  motor_inertia_kg_m2: 4.0e-7           # J_m -- our choice
  motor_efficiency: 0.9                 # eta in (0, 1] -- our choice
  motor_voltage_max_V: 12.0             # supply; voltages are clamped to [0, this]
  ground_effect_min_height_ratio: 0.5   # floor on z/R in (3-23)
  rotor_fade_speed_rad_s: 10.0          # rotor loads fade to 0 below this speed

controller:                   # Table 4-1; e = x - x_d, u = -kp e - ki int(e) - kd e_dot (docs/control.md)
  # integral_limit: clamp on int(e) [error unit * s]; integral_band: integrate only while |e| <= band
  # (integral separation, docs/control.md "Anti-windup"; .inf = the plain Table 4-1 law).
  roll:  {kp: 0.9,   ki: 0.3,  kd: 0.2,  integral_limit: 0.5, integral_band: 0.017453292519943295}  # -> U2 [N], band 1 deg
  pitch: {kp: 0.9,   ki: 0.3,  kd: 0.2,  integral_limit: 0.5, integral_band: 0.017453292519943295}  # -> U3 [N]
  yaw:   {kp: 0.06,  ki: 0.01, kd: 0.02, integral_limit: 1.0, integral_band: 0.017453292519943295}  # -> U4 [N m]
  x:     {kp: -0.09, ki: 0.0,  kd: -0.1, integral_limit: 1.0, integral_band: .inf}  # -> U_x [rad] (4-5)
  y:     {kp: 0.09,  ki: 0.0,  kd: 0.1,  integral_limit: 1.0, integral_band: .inf}  # -> U_y [rad] (4-6)
  z:     {kp: 8.0,   ki: 0.5,  kd: 10.0, integral_limit: 2.0, integral_band: 0.1}   # height loop -> r1 [N] (4-9)
  tilt_limit_deg: 20.0        # [deg] limit on the commanded roll and pitch
  min_cos_tilt: 0.5           # floor on cos(phi) cos(theta) in (4-10)
  rotor_speed_min_rad_s: 0.0  # mixer limits (the max is also capped at the speed u_max holds)
  rotor_speed_max_rad_s: 600.0
  use_model_hover_factors: true  # mixer b, d = the flown model's hover thrust/drag factors (complete
                                 # model: 1.5 % above A-1's b); false = A-1's b and d as printed
  on_estimate:                # the loops flown with fly_on: estimate instead of the Table 4-1 ones above (not in
                              # the thesis; docs/control.md "Flying on the estimate"); vehicle numbers, tilt limit,
                              # min_cos_tilt and rotor limits are the ones above. Every key optional.
    enabled: true             # false: fly the Table 4-1 loops above on the estimate too (0.41 m RMS on the default flight)
    roll:  {kp: 1.2,    ki: 0.4,  kd: 0.4,    integral_limit: 0.5, integral_band: 0.017453292519943295}  # Table 4-1, Kd x2
    pitch: {kp: 1.2,    ki: 0.4,  kd: 0.4,    integral_limit: 0.5, integral_band: 0.017453292519943295}
    yaw:   {kp: 0.06,   ki: 0.01, kd: 0.02,   integral_limit: 1.0, integral_band: 0.017453292519943295}  # Table 4-1
    x:     {kp: -0.408, ki: 0.0,  kd: -0.408, integral_limit: 1.0, integral_band: .inf}  # double pole at -2 rad/s
    y:     {kp: 0.408,  ki: 0.0,  kd: 0.408,  integral_limit: 1.0, integral_band: .inf}
    z:     {kp: 8.0,    ki: 0.5,  kd: 10.0,   integral_limit: 2.0, integral_band: 0.1}   # Table 4-1
    velocity_observer:
      bandwidth_rad_s: 6.0    # >= 0 [rad/s]: the D terms' velocity from the estimated position and the commanded
                              # thrust (triple pole at exp(-6 dt)); 0 = the estimate's velocity as it is
    acceleration_feedforward: true  # add the trajectory's acceleration (minimum_jerk) to U_x, U_y, r1
    disturbance_feedforward: true   # cancel the observer's disturbance (the estimate's tilt error times g, ...)

initial:
  position_ned_m: [1.5, 1.5, -0.3]   # [m] inside the room
  velocity_body_m_s: [0.0, 0.0, 0.0] # [m/s] u v w
  euler_deg: [0.0, 0.0, 0.0]         # [deg] phi theta psi (|theta| < 89)
  rate_body_rad_s: [0.0, 0.0, 0.0]   # [rad/s] p q r
  # rotor_speed_rad_s: [203.74, 203.74, 203.74, 203.74]  # [rad/s]; default: hover speed Omega_H

trajectory:                   # (4-3-5)
  mode: interpolated          # interpolated (default) | discrete | minimum_jerk
  waypoints:                  # required; times strictly increasing; every point inside the room
    - {t_s: 0.0,  x_m: 1.5, y_m: 1.5, z_m: -0.3, psi_deg: 0.0}    # 0.3 m above the floor
    - {t_s: 6.0,  x_m: 1.5, y_m: 1.5, z_m: -1.5, psi_deg: 0.0}    # take-off to 1.5 m
    - {t_s: 16.0, x_m: 2.6, y_m: 1.5, z_m: -1.5, psi_deg: 0.0}    # along x
    - {t_s: 26.0, x_m: 2.6, y_m: 2.6, z_m: -2.0, psi_deg: 20.0}   # along y, climbing, yawing
    - {t_s: 36.0, x_m: 1.5, y_m: 2.6, z_m: -2.0, psi_deg: 20.0}   # back along x
    - {t_s: 46.0, x_m: 1.5, y_m: 1.5, z_m: -1.5, psi_deg: 0.0}    # back to the start
    - {t_s: 56.0, x_m: 1.5, y_m: 1.5, z_m: -0.3, psi_deg: 0.0}    # down to 0.3 m

disturbances: []              # pulses on the body, e.g. a hit on a motor hub:
#  - {start_s: 20.0, duration_s: 0.05, force_body_N: [0, 0, 0], torque_body_Nm: [0.2, 0, 0]}

sensors:                      # App. A-2 (docs/sensors.md)
  gyro:
    enabled: true
    rate_hz: 100.0
    phase_us: 0
    initial_bias_rad_s: [0.027497528696628384, 0.028755996829197192, 0.018055130193044788]   # 1 ADC bit: 720/457, 720/437, 720/696 deg/s
    noise_sigma_rad_s: [0.0687, 0.0486, 0.0515]
    bias_walk_sigma: [0.2749752869662838, 0.28755996829197195, 0.18055130193044788]          # 10 bits (A-2)
    walk_model: held_rate     # held_rate: bias += sigma dt n per sample [sigma in rad/s^2], the model the
                              # thesis's filter Q implies; rate_density: bias += sigma sqrt(dt) n [rad/s/sqrt(s)]
  accelerometer:
    enabled: true
    rate_hz: 100.0
    phase_us: 0
    initial_bias_m_s2: [0.0981, 0.0981, 0.0981]
    noise_sigma_m_s2: [1.5247, 1.5376, 1.0]
    bias_walk_sigma: [0.9810000000000001, 0.9810000000000001, 0.9810000000000001]  # A-2 [m/s^3 when held_rate]
    walk_model: held_rate
  magnetometer:
    enabled: true
    rate_hz: 100.0
    phase_us: 0
    inclination_deg: 0.0      # App. A-2 as printed (looks swapped with the declination)
    declination_deg: 60.0
    noise_sigma: [0.0056, 0.0068, 0.0024]
    normalise: true
  ir:                         # per sensor: X1 +x, X2 -x, Y1 +y, Y2 -y, Z1 down, Z2 up
    X1: {enabled: true, type: GP2Y0A700K0F, rate_hz: 70.0, min_range_m: 1.0, max_range_m: 5.5, noise_sigma_m: 0.1, offset_body_m: [0.04, 0.0, 0.0]}
    X2: {enabled: true, type: GP2Y0A700K0F, offset_body_m: [-0.04, 0.0, 0.0]}
    Y1: {enabled: true, type: GP2Y0A700K0F, offset_body_m: [0.0, 0.04, 0.0]}
    Y2: {enabled: true, type: GP2Y0A700K0F, offset_body_m: [0.0, -0.04, 0.0]}
    Z1:                       # the fused pair of the real vehicle (9-1): short sensor below 1 m
      enabled: true
      type: GP2Y0A700K0F
      fused_pair: true
      switch_distance_m: 1.0
      near: {type: GP2Y0A02YK, rate_hz: 26.0, min_range_m: 0.2, max_range_m: 1.5, noise_sigma_m: 0.1}
      offset_body_m: [0.0, 0.0, 0.01]
    Z2: {enabled: true, type: GP2Y0A700K0F, offset_body_m: [0.0, 0.0, -0.01]}

telemetry:                    # the simulated downlink (docs/telemetry.md, "The simulator's stream")
  raw_bin: false              # true: also write DIR/raw.bin, the byte stream of 8-1 (60 bytes a pack at 100.8065 Hz)
  byte_error_rate: 0.0        # [0, 1] each byte replaced by a different random byte with this probability (seeded)
  ir_interference_p: 0.1      # [0, 1] chance that an IR update reads another sensor's beam (5-4-1; calibration/ir_signal.hpp)
  downlink_check: none        # none | crc7: the thesis frame (8-1), or a CRC-7 check byte a frame (80 bytes a pack; decode --check crc7)

fly_on: truth                 # truth | estimate: what the controller flies on (quadnav simulate --fly-on overrides)
estimator:                    # the in-loop full filter of fly_on: estimate (docs/control.md, "Flying on the estimate")
  ir: X1-X2-Y1-Y2-Z1-Z2       # IR sensors it uses (a string as `quadnav estimate --ir`; at least one)
  profile: robust             # robust | thesis (docs/reliability.md, "Profiles"): sets gate and the faults protections
  gate: true                  # chi-square innovation gates on the magnetometer and the IR ranges (thesis: false)
  init_window_s: 1.0          # (0, 60] s held still at the initial state while the filter averages its first samples
  faults:                    # as configs/estimate.yaml "faults" (the thesis profile: all off)
    ir_min_m: 0.2                           # [m] or -.inf; IR readings outside [ir_min_m, ir_max_m] are not applied
    ir_max_m: 5.5                           # [m] or .inf; the Sharp sensors' union range is [0.2, 5.5] (table 7-2)
    dead_reckoning_gap_s: 0.5               # [s] > 0 or .inf; an IMU gap this long ends dead reckoning
    fusion_timeout_s: 0.5                   # [s] > 0 or .inf; an axis's IR ranges rejected this long: reset to them
    mag_fusion_timeout_s: 5.0               # [s] > 0 or .inf; the magnetometer rejected this long: yaw reset to its heading
    validity:                               # when position, velocity, attitude are flagged invalid
      dead_reckoning_limit_s: 2.0
      max_position_sigma_m: 0.5
      max_velocity_sigma_m_s: 1.0
      max_attitude_sigma_deg: 10.0
      room_margin_m: 0.5
      rejection_streak_s: 0.25
    supervisor:                             # divergence supervisor: re-initialise from the measurements
      enabled: true
      room_margin_m: 0.5                    # [m] >= 0; position this far outside a wall: diverged
      nis_window_s: 1.0                     # [s] > 0; IR NIS averaged over this window ...
      nis_hold_s: 2.0                       # [s] >= 0; ... above its bound this long: diverged
      nis_probability: 0.999                # (0.5, 1]; bound = chi2inv(p, n) / n
      mag_nis: false                        # also the magnetometer's NIS as a trigger
      min_interval_s: 2.0                   # [s] >= 0; no second reset sooner
      reinit_window_s: 0.2                  # [s] > 0; measurements averaged for the reset
      reinit_acc_tolerance_m_s2: 3.0        # [m/s^2] > 0 or .inf; no reset while the mean accelerometer is farther from g
  imu_guard:                 # as configs/estimate.yaml "full.imu_guard"; nominal period = the gyro sample period
    enabled: true
    gyro_limit_deg_s: 500.0               # [deg/s] > 0; IDG-300 full scale
    acc_limit_m_s2: 29.418                # [m/s^2] > 0; ADXL330 full scale, 3 g
    limit_fraction: 0.999                 # [0.5, 1]; |value| >= fraction * limit counts as clipped
    clipped_gyro_var: 1.0                 # [(rad/s)^2] >= 0; Q (per q_sample_period_s) of a clipped gyro axis
    clipped_acc_var: 25.0                 # [(m/s^2)^2] >= 0; Q of a clipped accelerometer axis
    gap_periods: 5.0                      # >= 1 or .inf; gap: held IMU sample older than this many periods
    gap_q_scale: 10.0                     # >= 1; Q factor while predicting across a gap
    reject_fraction: 2.0                  # >= 1 or .inf; |value| > fraction * limit: rejected
  engine: ekf                # ekf | ukf: the full filter's engine, as configs/estimate.yaml "full.engine"
  ukf:                       # as configs/estimate.yaml "full.ukf"
    alpha: 1.0
    beta: 2.0
    kappa: 0.0
    skip_ambiguous: true

sensor_limits:                # the IMU's full scale: every sample is clamped to it (docs/reliability.md, "Faults")
  enabled: true               # on by default: the real sensors saturate; the default flight stays far inside
  gyro_limit_deg_s: 500.0     # IDG-300 +-500 deg/s
  acc_limit_g: 3.0            # ADXL330 +-3 g (g = 9.806 m/s^2)

# Injected faults (docs/reliability.md, "Faults"): a list; none by default. Times count from the
# release (as the disturbances). Every entry has type, start_s >= 0 and duration_s > 0; IR faults
# name the sensor (X1 X2 Y1 Y2 Z1 Z2); a key that does not apply to the type is an error.
faults: []
#  - {type: ir_dead, sensor: X1, start_s: 8.0, duration_s: 3.0}                 # no samples
#  - {type: ir_stuck, sensor: Z1, start_s: 8.0, duration_s: 3.0, value_m: 0.6}  # value_m optional: default the last good reading
#  - {type: ir_spikes, sensor: Y1, start_s: 8.0, duration_s: 3.0, probability: 0.3, size_m: 1.0}  # +-size_m with probability (per sample)
#  - {type: ir_out_of_range, sensor: X2, start_s: 8.0, duration_s: 3.0, value_m: 9.0}  # every sample reads value_m
#  - {type: mag_throttle, start_s: 8.0, duration_s: 3.0, field_body: [0.0, 0.8, 0.0]}   # adds field_body x (U1 / max thrust), earth-field units
#  - {type: mag_magnet, start_s: 8.0, duration_s: 3.0, field_body: [0.4, 0.0, 0.2]}     # adds field_body, earth-field units
#  - {type: gyro_saturation, start_s: 8.0, duration_s: 3.0, limit_deg_s: 3.0}   # the gyro clips at +-limit during the window
#  - {type: acc_clipping, start_s: 8.0, duration_s: 3.0, limit_g: 0.95}         # the accelerometer clips at +-limit
#  - {type: imu_drop, start_s: 8.0, duration_s: 0.3, probability: 1.0}          # each IMU sample (gyro + acc) dropped with probability
#  - {type: time_jump, start_s: 8.0, duration_s: 3.0, jump_s: 0.5}              # logged time stamps offset by jump_s during the window
