# quadnav estimate --filter ahrs --config configs/real-imu.yaml: ONE parameter set for a modern
# MEMS IMU with an optical reference (the BROAD trials, 285.7 Hz). The error-state (quaternion)
# AHRS; keys not given keep the thesis defaults of configs/estimate.yaml. Measured on the four real
# BROAD trials (docs/estimation.md, "Real data (BROAD)"; tools/broad_ahrs_table.py): total attitude
# RMSE 1.14 / 1.97 / 1.89 / 0.51 deg on trials 07 / 33 / 10 / 16, 99.6-100 % of the moving rows
# inside the 99 % bound of the attitude error, mean attitude NEES 1.1-3.0.
# Still-window statistics of the four trials (first 1 s): gyro sigma 0.0013-0.0019 rad/s per
# sample, acc sigma 0.04-0.08 m/s^2, mag sigma 0.6-0.8 uT of a 44.5 uT field (15 uT horizontal).
#
# The variances below are per sample at q_sample_period_s. Apart from the bias walk and the
# scale error, each is a physical sigma^2 times C = 400: the errors they stand for (the hand's
# acceleration, rate errors in motion, field distortions) are not white but correlated over the
# motion's time scale, and a correlated error of variance sigma^2 and correlation time tau_c acts
# on a filter like white noise of C = 2 tau_c / dt times its variance per sample. C = 400 is
# tau_c = 0.7 s, a motion bandwidth of 1/(2 pi tau_c) = 0.23 Hz (the horizontal accelerations'
# measured correlation times are 0.04-0.28 s). C, the low-passed acc sigma and the gyro scale
# error are the three numbers chosen on the data: the leave-one-out over a grid of them
# (tools/broad_ahrs_table.py --loo) picks this point on every three-trial subset
# (docs/estimation.md, "Real data (BROAD)").

magnetometer:
  estimate_reference: true   # BROAD's heading is magnetic north: the field (direction, dip and
                             # norm in uT) is measured in the still first second

init_window_s: 1.0           # [s] the logs start with >= 1 s at rest
init_gyro_bias_from_window: true  # [-] the mean gyro of that second is the initial bias
init_max_rate_rad_s: 0.05    # [rad/s] refuse a start that is not still (all four: < 0.01)
gyro_hold: current           # BROAD's gyro sample at t_k is the rate over the step ending at t_k;
                             # holding the previous one lags half a sample
imu_delay_s: 0.0024         # [s] the IMU's samples lag the optical clock by 4.1 ms (1.17-1.18 rows:
                             # the gyro against the optical body rate on all four trials,
                             # tools/broad_imu_lag.py); the step into row k already spans the half
                             # row before t_k, so the IMU is read 4.1 - 1.75 = 2.4 ms later

ahrs:
  formulation: mekf          # unit quaternion + 3-vector attitude error (earth frame): no Euler
                             # singularity at the hand-held logs' 90-180 deg of tilt
  q_sample_period_s: 0.0035  # [s] the log's own sample period: the variances below are per sample
  gyro_noise_var: [4.0e-3, 4.0e-3, 4.0e-3]  # [(rad/s)^2] C x (0.0032 rad/s)^2: twice the
                             # still-window noise (0.0017 rad/s), for the rate errors of motion
  gyro_scale_sigma: 0.01     # [-] rate error 0.01 |omega| per sample: a constant scale/misalignment
                             # error s acts as s sqrt(C) per sample, so s = 0.05 % (a calibrated MEMS
                             # gyro: 0.05-0.3 %); it dominates Q above 6 rad/s (trial 07: 25 rad/s).
                             # 0.02 before the IMU's lag was corrected (imu_delay_s), which the term
                             # partly stood for: a late rate is an error that grows with the motion
  gyro_bias_walk_var: [2.5e-8, 2.5e-8, 2.5e-8]  # [(rad/s)^2] per sample: bias sigma 1e-4 rad/s
                             # after 120 s, the change of the still-window gyro mean between the
                             # first and the last still phase of the trials (0.00-0.17 mrad/s)
  accel_lowpass_tau_s: 3.0   # [s] the accelerometer enters low-passed in an almost-inertial frame:
                             # a bounded velocity's acceleration averages out over a few seconds
                             # (cutoff 0.075 Hz, 1/3 of the motion's 0.23 Hz bandwidth)
  acc_var: [0.4, 0.4, 0.4]   # [(m/s^2)^2] C x (0.032 m/s^2)^2: what is left of the hand's
                             # acceleration after the low-pass (a velocity change of 0.1 m/s over
                             # tau), below the sensor's per-sample noise (0.043 m/s^2)
  initial_sigma_gyro_bias_rad_s: 0.005  # [rad/s] after the 1 s average
  ekf:
    integrator: rk4          # (the error state is linear; rk4 matters for the Euler formulation)
    discretisation: van_loan
  accel_motion:
    enabled: false           # no per-sample motion weighting: the low-pass handles the motion
  mag_disturbance:
    heading_only: true       # the magnetometer turns the heading only: a disturbed field cannot tilt
    heading_var_rad2: 3.04   # [rad^2] C x (5 deg)^2: the heading of a 0.75 uT-noisy 15 uT
                             # horizontal field (2.9 deg) plus the room's field distortions (2-3 deg)
    norm_tolerance: 0.1      # [-] trial 33's magnet moves |m| from 44.5 uT to 16-68 uT
    dip_tolerance_deg: 10.0  # [deg] catches a disturbance that keeps the norm but turns the field
    recovery_s: 1.0          # [s] the field is trusted again 1 s after the last disturbed sample
  rest:
    enabled: true            # zero-rate bias measurement in still phases
    gyro_threshold_rad_s: 0.02  # [rad/s] still: noise + bias < 0.01; slow motion is > 0.02
    acc_threshold_m_s2: 0.3  # [m/s^2] ||f| - g|
    min_duration_s: 0.5      # [s]
    rate_var: [4.0e-3, 4.0e-3, 4.0e-3]  # [(rad/s)^2] a rest sample is trusted as much as the gyro
                             # in motion: the bias at rest is not the bias in motion (the
                             # still-phase sensor noise alone, 1e-5, costs 0.2 deg on 10 and 33)
