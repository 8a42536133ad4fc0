# A user member's conf file, found through hydra.searchpath: its module path and parameters.
kind: user_members.pd_joint
params:
  kp: 400.0
  kd: 40.0
  N: [0.5, 5.0]
