accelerometer: {gravity_m_s2: .nan}
static_segment: {max_duration_s: .inf, acc_std_max_counts: -.inf}
