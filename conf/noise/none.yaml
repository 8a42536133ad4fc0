power: 0.0
sample_time: 0.001
