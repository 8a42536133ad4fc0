# Baseline: conventional integer-order super-twisting (the beta = 1 limit without the fractional
# and adaptive terms): s = e_dot + k2_bar e; reads k2_bar, k1, k2, N as the proposed method.
defaults:
  - aofstsm
  - _self_
kind: sta
