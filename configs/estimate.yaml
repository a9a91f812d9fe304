# quadnav estimate --config: every key load_estimate_config accepts, at its built-in default
# (the robust profile; configs/thesis.yaml is the thesis reproduction). Every key is optional; a
# missing key keeps the default below.
# Unknown keys, wrong types and out-of-range values are errors naming the file, key and line.
# Reference: docs/configuration.md, "Estimation config (`quadnav estimate --config`)".
# The real-data set for BROAD (modern MEMS IMU, magnetic disturbances) is configs/real-imu.yaml.

profile: robust            # robust | thesis (docs/reliability.md, "Profiles"); read first: sets the full
                           # filter's gate, the AHRS's magnetometer gate and the protections of "faults"
                           # below, which later keys override

room:                      # the box of (5-9), App. A-2 (both filters)
  x_room_m: 4.0            # [m] 0.01 ... 1e4
  y_room_m: 4.0            # [m] 0.01 ... 1e4
  z_room_m: 4.0            # [m] 0.01 ... 1e4
  psi_room_deg: 0.0        # [deg] heading of the room's x axis, [-360, 360]

magnetometer:
  inclination_deg: 0.0     # [deg] App. A-2 as printed, [-89.9, 89.9] (a heading needs a horizontal field)
  declination_deg: 60.0    # [deg] App. A-2 as printed, [-180, 180]
  # reference_ned: [1, 0, 0]  # unit field in the room frame; overrides the two angles (no default)
  # reference_norm: 50.0      # [data unit, e.g. uT] undisturbed field norm for the AHRS norm check
  estimate_reference: false  # true: reference field (and norm) from the init window (real logs)

init_window_s: 0.1         # [s] >= 0; samples averaged to initialise, the vehicle at rest
score_after_s: 0.0         # [s] >= 0; skip the first seconds in RMSE/NEES
init_gyro_bias_from_window: false  # AHRS: initial gyro bias = mean gyro of the init window
init_max_rate_rad_s: .inf  # [rad/s] >= 0 or .inf; error if the init window is not this still
gyro_hold: previous        # previous | current: IMU sample driving the step into row k (AHRS: gyro; full: gyro and acc)

ahrs:                      # App. F-1 tuning (variances of samples at q_sample_period_s)
  gyro_noise_var: [0.005, 0.002, 0.003]   # [(rad/s)^2] 0 ... 1e6, F-1 Q(1:3)
  gyro_bias_walk_var: [0.08, 0.08, 0.03]  # [(rad/s^2)^2] 0 ... 1e6, F-1 Q(4:6)
  acc_var: [2.0, 2.0, 1.0]                # [(m/s^2)^2] (0, 1e6], F-1 R(1:3)
  mag_var: [3.0e-5, 5.0e-5, 6.0e-6]       # [-] (0, 1e6] (normalised field), F-1 R(4:6)
  q_sample_period_s: 0.01                 # [s] > 0, A-1 dt; Qc = Q * q_sample_period_s
  initial_sigma_gyro_bias_rad_s: 0.05     # [rad/s] > 0
  gate: false                             # chi-square gate on acc and mag (robust: mag only, below)
  gate_probability: 0.999                 # (0.5, 1)
  ekf:
    integrator: euler                     # euler (6-10) | rk4
    discretisation: van_loan              # van_loan | thesis (6-12, 6-13)
  accel_motion:                           # motion-adaptive accelerometer R (off: thesis)
    enabled: false
    norm_gain: 0.0                        # [-] >= 0; sigma added per m/s^2 of ||f| - g|
    rate_gain_m_s2_per_rad_s: 0.0         # [m/s^2 per rad/s] >= 0; sigma added per rad/s
    reject_norm_m_s2: .inf                # [m/s^2] > 0 or .inf; skip samples with ||f| - g| above
    # gate: false                         # chi-square gate on acc only; overrides ahrs.gate when set
    # gate_probability: 0.999             # (0.5, 1); overrides ahrs.gate_probability for acc
  mag_disturbance:                        # magnetic disturbance handling (off: thesis)
    heading_only: false                   # heading of the tilt-compensated field, yaw only
    heading_var_rad2: 0.01                # [rad^2] (0, 1e6]; R of the heading
    norm_tolerance: .inf                  # [-] > 0 or .inf; reject | |m| / reference_norm - 1 | above
    dip_tolerance_deg: .inf               # [deg] > 0 or .inf; reject |dip - reference dip| above
    recovery_s: 0.0                       # [s] >= 0; keep rejecting this long after a disturbance
    gate: true                            # chi-square gate on mag only; overrides ahrs.gate (the thesis profile: false)
    gate_probability: 0.999               # (0.5, 1); overrides ahrs.gate_probability for mag
  rest:                                   # rest detection: zero-rate bias measurement (off: thesis)
    enabled: false
    gyro_threshold_rad_s: 0.05            # [rad/s] > 0; |gyro| below this ...
    acc_threshold_m_s2: 0.3               # [m/s^2] > 0; ... and ||f| - g| below this ...
    min_duration_s: 0.5                   # [s] >= 0; ... for this long
    rate_var: [1.0e-5, 1.0e-5, 1.0e-5]    # [(rad/s)^2] (0, 1e6]; R of the bias measurement

full:                      # App. H-1 tuning of the 15-state filter
  gyro_noise_var: [0.005, 0.002, 0.003]   # [(rad/s)^2] 0 ... 1e6, H-1 Q(1:3)
  gyro_bias_walk_var: [0.08, 0.08, 0.03]  # [(rad/s^2)^2] 0 ... 1e6, H-1 Q(4:6)
  acc_noise_var: [2.0, 2.0, 1.0]          # [(m/s^2)^2] 0 ... 1e6, H-1 Q(7:9)
  acc_bias_walk_var: [1.0, 1.0, 1.0]      # [(m/s^3)^2] 0 ... 1e6, H-1 Q(10:12)
  q_sample_period_s: 0.01                 # [s] > 0, A-1 dt
  mag_var: [3.0e-5, 5.0e-5, 6.0e-6]       # [-] (0, 1e6], H-1 R(1:3)
  ir_var_m2: 0.01                         # [m^2] (0, 1e6], every IR sensor, H-1 R(4:9)
  ir_form: exact                          # exact | small_angle (6-34d..i verbatim)
  formulation: euler                      # euler (6-29, the thesis) | mekf (error state, unit quaternion;
                                          # needs engine ekf and ir_form exact; docs/estimation.md)
  gate: true                              # chi-square gate on mag and IR (the thesis profile: false)
  gate_probability: 0.999                 # (0.5, 1)
  ekf:
    integrator: euler                     # euler | rk4
    discretisation: van_loan              # van_loan | thesis
  engine: ekf                             # ekf (chapter 6) | ukf (sigma points, 6-6; docs/estimation.md "Sigma-point engine")
  ukf:                                    # engine: ukf only
    alpha: 1.0                            # [1e-4, 1] sigma-point spread
    beta: 2.0                             # >= 0 (2: Gaussian prior)
    kappa: 0.0                            # [-14, 100] (n + kappa > 0, n = 15)
    skip_ambiguous: true                  # skip an IR sample whose sigma points' rays meet different walls (counted)
  imu_guard:                              # IMU faults (docs/reliability.md, "Faults"); on by default
    enabled: true
    gyro_limit_deg_s: 500.0               # [deg/s] > 0; IDG-300 full scale
    acc_limit_m_s2: 29.418                # [m/s^2] > 0; ADXL330 full scale, 3 g
    limit_fraction: 0.999                 # [0.5, 1]; |value| >= fraction * limit counts as clipped
    clipped_gyro_var: 1.0                 # [(rad/s)^2] 0 ... 1e6; Q (per q_sample_period_s) of a clipped gyro axis
    clipped_acc_var: 25.0                 # [(m/s^2)^2] 0 ... 1e6; Q of a clipped accelerometer axis
    gap_periods: 5.0                      # >= 1 or .inf; gap: held IMU sample older than this many periods
    gap_q_scale: 10.0                     # >= 1; Q factor while predicting across a gap
    reject_fraction: 2.0                  # >= 1 or .inf; |value| > fraction * limit: rejected, never integrated

faults:                    # full filter, offline (docs/reliability.md, "Faults"); the thesis profile: all off
  ir_min_m: 0.2                           # [m] or -.inf; IR readings outside [ir_min_m, ir_max_m] are not applied
  ir_max_m: 5.5                           # [m] or .inf; the Sharp sensors' union range is [0.2, 5.5] (table 7-2)
  dead_reckoning_gap_s: 0.5               # [s] > 0 or .inf; an IMU gap this long ends dead reckoning (re-initialise)
  fusion_timeout_s: 0.5                   # [s] > 0 or .inf; an axis's IR ranges rejected this long: reset to them
  mag_fusion_timeout_s: 5.0               # [s] > 0 or .inf; full filter and AHRS: the magnetometer rejected this long: yaw reset to its heading
  validity:                               # when position, velocity, attitude are flagged invalid (estimate.csv *_valid)
    dead_reckoning_limit_s: 2.0           # [s] > 0; position, velocity: no accepted IR range for this long
    max_position_sigma_m: 0.5             # [m] > 0; largest position sigma
    max_velocity_sigma_m_s: 1.0           # [m/s] > 0; largest velocity sigma
    max_attitude_sigma_deg: 10.0          # (0, 180] deg; largest attitude sigma
    room_margin_m: 0.5                    # [m] >= 0; position this far outside the room
    rejection_streak_s: 0.25              # [s] > 0; an axis's IR ranges (the magnetometer's readings) only rejected by the gate this long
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
