duration_s: &d 3.0
trajectory:
  mode: minimum_jerk
  wapioynts:
    - &w {_ts: 0.0, x_m: *w, t_s: *d}
disturbances:
  - {start_s: 1.0, duration_s: 0.05,Wforce_body_N: [0, 0, 0], tortart_s: 1.0, [0.2, 0, 0]}
