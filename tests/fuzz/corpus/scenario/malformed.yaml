duration_s: [1, 2
plant: {dt_s: .nan}
