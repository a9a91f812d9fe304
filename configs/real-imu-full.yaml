# The error-state full filter on a modern MEMS IMU (the semi-real BROAD trials of
# ../shared/data/broad-ranges/, 285.7 Hz): the full filter's real-data profile (issue 15 items 2,
# 4, 5); docs/estimation.md, "Error-state full filter". Appended to a trial's
# room.yaml (`quadnav estimate` takes one --config):
#   cat TRIAL.room.yaml configs/real-imu-full.yaml > /tmp/cfg.yaml
#   quadnav estimate TRIAL.sensors.csv --reference TRIAL.reference.csv --filter full --config /tmp/cfg.yaml \
#       --window reference --out OUT
# One set for both trials. Still-window statistics (first 1 s of trials 10 and 16): gyro sigma
# 0.0014-0.0019 rad/s per sample, acc sigma 0.041-0.076 m/s^2, unit field 0.005-0.016 per axis.
# The IMU's noise terms are the still-window variance times C = 100: the errors they stand for in
# motion (scale factor and misalignment, the hand's vibration) are correlated over tau_c, and a
# correlated error acts on a filter like white noise of C = 2 tau_c / dt times its variance; C = 100
# is tau_c = 0.175 s, inside the 0.04-0.28 s measured for the horizontal accelerations
# (configs/real-imu.yaml). Measured (`quadnav estimate` as above with `--window reference`, the span
# in which the semi-real logs have ranges, or tools/broad_full_table.py; tests/replay/broad_test.cpp,
# BroadReal.ErrorStateFullFilter*): trial 10 2.3 cm, 0.53 deg; trial 16 2.4 cm, 0.45 deg; verdict ok.

init_window_s: 1.0           # [s] both logs start with >= 1 s at rest
gyro_hold: current           # BROAD's IMU sample at t_k is the motion over the step ending at t_k (as
                             # configs/real-imu.yaml): the step into row k integrates row k's gyro and
                             # accelerometer. Holding the previous row's (the thesis's loop) puts the
                             # IMU one row (3.5 ms) behind the ranges and the reference, which at trial
                             # 16's 18 m/s^2 RMS of acceleration is a velocity error of 0.06 m/s: 1.18 deg
imu_delay_s: 0.0024         # [s] as configs/real-imu.yaml (same IMU, same clock): the samples lag the
                             # optical clock, from which the ranges were computed, by 4.1 ms
                             # (tools/broad_imu_lag.py), of which the hold above takes 1.75 ms

full:
  formulation: mekf          # unit quaternion + earth-frame attitude error, NED velocity
  q_sample_period_s: 0.0035  # [s] the log's sample period: the variances below are per sample
  gyro_noise_var: [3.0e-4, 3.0e-4, 3.0e-4]  # [(rad/s)^2] C x (0.0017 rad/s)^2
  gyro_bias_walk_var: [2.5e-8, 2.5e-8, 2.5e-8]  # [(rad/s)^2] as configs/real-imu.yaml (same IMU):
                             # 1e-4 rad/s after 120 s, the change of the still-window gyro mean
  acc_noise_var: [0.36, 0.36, 0.36]  # [(m/s^2)^2] C x (0.06 m/s^2)^2
  acc_bias_walk_var: [1.75e-9, 1.75e-9, 1.75e-9]  # [(m/s^2)^2] sigma 0.01 m/s^2 after 200 s (57000
                             # samples): the bias against the optical attitude moves by 0.002-0.013
                             # m/s^2 between the first and the last still phase of the two trials
  gyro_scale_sigma: 0.01     # [-] the gyro's scale-factor and misalignment error, as configs/real-imu.yaml
                             # (same IMU): (0.01 |omega|)^2 added to the gyro noise of each step
  mag_heading_only: true     # the field turns the heading only: its dip varies across the room
  mag_heading_var_rad2: 3.04 # [rad^2] configs/real-imu.yaml's heading: C = 400 x (5 deg)^2, a 0.75
                             # uT-noisy 15 uT horizontal field (2.9 deg) plus the room's distortions
  ir_var_m2: 0.01            # [m^2] the ranges' sigma of 0.1 m (broad-ranges/README.md)
  imu_guard:
    gyro_limit_deg_s: 2000   # [deg/s] the logs reach 600 deg/s and 8.9 g, beyond the thesis IMU's
    acc_limit_m_s2: 156.9    # [m/s^2] 500 deg/s / 3 g (IDG-300, ADXL330), whose guard would clip and
                             # reject trial 16's samples; 2000 deg/s and 16 g are a MEMS IMU's ranges
