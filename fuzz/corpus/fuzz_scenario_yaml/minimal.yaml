duration_s: 5.0
trajectory:
  waypoints:
    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3, psi_deg: 0.0}
    - {t_s: 4.0, x_m: 2.0, y_m: 1.5, z_m: -1.0, psi_deg: 10.0}
