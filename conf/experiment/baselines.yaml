# @package _global_
# The proposed method against the baselines researchers compare with (built-in members):
# conventional integer-order super-twisting (sta), boundary-layer SMC, computed-torque PD (the
# model-based upper bound: a perfect model) and FONFTSM, SF, no noise, with N = diag(0.5, 5) so
# that joint 2 is not starved of gain (README table).
#   aofstsm experiment=baselines
defaults:
  - override /noise: none
controller:
  N: [0.5, 5.0]
study:
  name: baselines
  title: "AOFSTSM vs baselines (SF, N = diag(0.5, 5), no noise)"
  figures: [tracking_error, torque]
hydra:
  sweeper:
    params:
      controller: aofstsm,sta,boundary_layer,computed_torque,fonftsm
