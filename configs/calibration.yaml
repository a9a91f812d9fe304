# quadnav calibration constants: `quadnav calibrate RAW.csv --calib configs/calibration.yaml --out DIR`.
#
# Every key with its unit and its default. The defaults are the values of the thesis's
# appendix C (the vehicle and test room of Wierema 2008); where App. C is silent the default is
# ours and docs/calibration.md says why. Every key is optional (a missing key keeps its default),
# except static_segment.t_start_s / t_end_s with mode: range. Unknown keys, wrong types,
# non-finite or out-of-range values are errors naming this file, the key and the line.
# Angles in degrees (keys ending _deg), everything else SI with the unit in the key's name.
# Counts are the downlink's raw values (table 8-2).

gyro:
  # App. C "Gyro X/Y/Z calibration factor" [rad/s per ADC step]:
  # 720*pi/(457*180), 720*pi/(437*180), 720*pi/(696*180). Non-zero, |factor| <= 1; a negative one flips an axis.
  scale_rad_s_per_count: [0.027497528696628387, 0.028755996829197192, 0.018055130193044788]
  # Counts at zero rate [count], 0..1023. Replaced by the static-segment mean unless
  # static_segment.mode is none.
  zero_counts: [512.0, 512.0, 512.0]

accelerometer:
  # App. C "Accelerometer X/Y/Z calibration factor" = 9.8065/100 [m/s^2 per ADC step]; non-zero, |factor| <= 10.
  scale_m_s2_per_count: [0.098065, 0.098065, 0.098065]
  # Counts at zero specific force [count], 0..1023 (acc_z then reads zero - 100 at rest, level).
  # Replaced by the static-segment estimate unless static_segment.mode is none.
  zero_counts: [512.0, 512.0, 512.0]
  # g of the calibration [m/s^2] (App. C: 1 g = 100 counts); the static segment's expected
  # specific force (8-1) uses it.
  gravity_m_s2: 9.8065

static_segment:
  # Where the gyro and accelerometer zeros are measured (9-1-1, 9-1-2):
  #   auto  - the first run of windows of min_duration_s in which every gyro axis's standard
  #           deviation is <= gyro_std_max_counts (and every accelerometer axis's <= acc_std_max_counts)
  #   range - the segment [t_start_s, t_end_s] of the log (both keys required)
  #   none  - use zero_counts above as they are
  mode: auto
  t_start_s: 0.0            # [s] mode range only
  t_end_s: 0.0              # [s] mode range only, > t_start_s
  min_duration_s: 1.0       # [s] > 0, the detection window
  max_duration_s: .inf      # [s] >= min_duration_s; .inf = the whole still run
  gyro_std_max_counts: 1.5  # [count] > 0
  acc_std_max_counts: .inf  # [count] > 0; .inf = the accelerometer is not looked at
  # Attitude of the vehicle during the segment [deg], -90..90: its specific force (8-1) is
  # removed from the accelerometer means. Level by default.
  roll_deg: 0.0
  pitch_deg: 0.0

magnetometer:
  # 9-1-3: subtract the motors' field, a second-order polynomial of the throttle u in [0, 1].
  throttle_correction: true
  # App. C "Magnetometer X/Y/Z thrust polynomial coefficients" [count], in the order
  # [c2, c1, c0]: change of the reading = c2 u^2 + c1 u + c0.
  throttle_poly_x_counts: [-62.58, -3.63, -2.90]
  throttle_poly_y_counts: [12.09, 21.90, 1.52]
  throttle_poly_z_counts: [-125.71, -3.07, -3.30]
  # [s] > 0: a magnetometer sample needs a throttle reading at most this old, else it is rejected.
  throttle_max_age_s: 0.5
  # [count] in (0, 32767]: counts of the unit field, used only to SIMULATE raw counts (the
  # ground normalises every sample, 9-1-3). Not in the thesis.
  field_counts: 2000.0

rc:
  # PPM pulse widths as the input-capture timer counts them (onboard/controller.hpp).
  tick_s: 5.0e-7               # [s] > 0, one timer tick (16 MHz / 8)
  throttle_min_ticks: 2000.0   # [tick] 0..65535, throttle stick at the bottom = throttle 0
  throttle_span_ticks: 2000.0  # [tick] > 0, throttle 1 at min + span
  neutral_ticks: 3000.0        # [tick] 0..65535, roll/pitch/yaw stick centre
  stick_span_ticks: 1000.0     # [tick] > 0, |stick| = 1 at neutral +/- span

battery:
  # [V per count] > 0. Not in the thesis (no divider given): 15 V full scale, a placeholder.
  volts_per_count: 0.01466275659824047

ir:
  # Per sensor type:
  #   a_count_m, b_m   (9-1) in its corrected form d = a / IR + b (IR in counts, d in metres;
  #                    docs/calibration.md), App. C coefficients. a [count m] > 0, b [m] in [-1, 1].
  #   min/max_range_m  usable range, table 7-2 [m]; min >= 0 and > b, max > min. A preprocessed
  #                    reading outside it is dropped.
  #   update_rate_hz   the sensor's own refresh rate, 5-4-1 [Hz] 0.001 ... 1e6 (simulation of the raw stream)
  #   max_window       9-1-4: maximum over the last n downlink samples (interference) [samples], 1..1000
  #   median_window    9-1-4: then the median over the last m maxima (spikes) [samples], 1..1000
  #                    n and m are not in the thesis: ours, from the sensor's refresh period.
  #   bias_correction_m  [m] in [-1, 1], added to every preprocessed range. The maximum picks the
  #                    shortest of several noisy ranges: it reads short by about one standard
  #                    deviation of the per-update range noise. 0 = the thesis's pipeline.
  gp2y0a02yk:
    a_count_m: 207.62
    b_m: -0.0382
    min_range_m: 0.2
    max_range_m: 1.5
    update_rate_hz: 26.0
    max_window: 7
    median_window: 5
    bias_correction_m: 0.0
  gp2y0a700k0f:        # App. C "GP2Y0A0700"
    a_count_m: 905.65
    b_m: -0.015
    min_range_m: 1.0
    max_range_m: 5.5
    update_rate_hz: 70.0
    max_window: 5
    median_window: 5
    bias_correction_m: 0.0
  # Sensor type on each channel (gp2y0a02yk or gp2y0a700k0f). 7-3-6: five GP2Y0A700K0F and one
  # GP2Y0A02YK; which Z address carries which is our choice.
  types:
    x1: gp2y0a700k0f
    x2: gp2y0a700k0f
    y1: gp2y0a700k0f
    y2: gp2y0a700k0f
    z1: gp2y0a700k0f
    z2: gp2y0a02yk
  # true: ir_z2 is a second DOWNWARD sensor (the real vehicle, 7-3-6), fused with ir_z1 into
  # ir_z1_m, and ir_z2_m is not written; z1 and z2 must then be of different types.
  # false: ir_z2 looks up at the ceiling (ir_z2_m), as in the thesis's simulations.
  downward_pair: true
  fuse_switch_m: 1.0      # [m] > 0, 9-1-4: the GP2Y0A02YK below, the GP2Y0A700K0F above
  max_gap_s: 0.1          # [s] > 0, a longer gap in a channel restarts its windows
  # App. C lever arms [m], 0..1, along each sensor's axis from the centre of gravity.
  # lever_arm_correction: true adds them to the ranges (ranges from the CoG, as the thesis fed
  # its filter); false leaves ranges from the sensors (quadnav's estimator models the mounting
  # points itself: do not apply them twice).
  lever_arm_correction: false
  offset_x_m: 0.04        # App. C "X position horizontal IR sensors"
  offset_y_m: 0.04        # App. C "Y position horizontal IR sensors"
  offset_z_m: 0.01        # App. C "Z position vertical IR sensors"

room:
  # App. C test room; `quadnav fit room` measures your own (10-2).
  x_room_m: 4.05          # [m] 0.01 ... 1e4
  y_room_m: 3.82          # [m] 0.01 ... 1e4
  z_room_m: 2.56          # [m] 0.01 ... 1e4
  psi_room_deg: 87.0      # [deg] -360..360, heading of the room's x axis (5-6)
