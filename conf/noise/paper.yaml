# Sect. 5.3: band-limited white noise, power 4e-8 at Ts = 1e-3 -> sigma = 6.3246e-3 rad (docs/model.md §3).
power: 4.0e-8
sample_time: 0.001
