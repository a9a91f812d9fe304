duration_s: 5.0
trajectory:
  waypoints:
    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3, psi_deg: 0.0}
    - {t_s: 4.0, x_m: 2.0, y_m: 1.5, z_m: -1.0, psi_deg: 10.0}
sensors:
  ir:
    Z1: {enabled: true, type: GP2Y0A02YK, fused_pair: false}
    Z2: {enabled: false}
  gyro: {rate_hz: 381.0, phase_us: 7, walk_model: rate_density}
telemetry: {raw_bin: true, byte_error_rate: 0.5}
initial: {rotor_speed_rad_s: [200, 200, 200, 200], euler_deg: [0, 88.9, 0]}
