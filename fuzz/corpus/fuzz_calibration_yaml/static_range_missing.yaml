static_segment: {mode: range}
