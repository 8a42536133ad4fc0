# Baseline: boundary-layer SMC, u = qdd_d - k2_bar e_dot - k1 sat(s / phi); k2_bar, k1, N as the
# proposed method, phi the layer width.
defaults:
  - aofstsm
  - _self_
kind: boundary_layer
params:
  phi: 0.05
