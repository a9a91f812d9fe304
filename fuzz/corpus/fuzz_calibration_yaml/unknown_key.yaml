gyro: {scale: 1}
