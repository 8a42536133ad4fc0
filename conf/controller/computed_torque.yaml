# Baseline: computed-torque PD (model-based, the plant's own M, C q_dot + G + d at the estimate):
# tau = M(q_hat) (qdd_d - kd e_dot - kp e) + C q_hat_dot + G + d; kp, kd per joint.
defaults:
  - aofstsm
  - _self_
kind: computed_torque
params:
  kp: 400.0
  kd: 40.0
