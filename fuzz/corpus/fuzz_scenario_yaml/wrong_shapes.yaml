duration_s: [1]
trajectory: 3
room: []
