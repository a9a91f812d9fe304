static_segment: {mode: range, t_start_s: 3.0, t_end_s: 1.0}
