duration_s: &d 3.0
trajectory:
  mode: minimum_jerk
  waypoints:
    - &w {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3, psi_deg: 0.0}
    - {<<: *w, t_s: *d}
disturbances:
  - {start_s: 1.0, duration_s: 0.05, force_body_N: [0, 0, 0], torque_body_Nm: [0.2, 0, 0]}
