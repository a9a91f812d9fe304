gyro: {zero_counts: [512, 512
