# The golden-output flight (tests/golden/README.md): the built-in default flight's vehicle,
# controller and sensors (App. A-1, A-2, Table 4-1), cut to 6 s: the take-off, then a short leg
# along x and y with a height change and a 10 deg yaw, so every sensor and filter state moves.
name: golden-short-flight
duration_s: 6.0
seed: 7
trajectory:
  waypoints:
    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3, psi_deg: 0.0}
    - {t_s: 2.5, x_m: 1.5, y_m: 1.5, z_m: -1.2, psi_deg: 0.0}
    - {t_s: 5.0, x_m: 1.9, y_m: 1.7, z_m: -1.4, psi_deg: 10.0}
    - {t_s: 6.0, x_m: 1.9, y_m: 1.7, z_m: -1.4, psi_deg: 10.0}
